/* main.c — scara-fc, the firmware as a Linux process (see fw_node.h and `scara-fc --help`). */
#include <stddef.h>

#include "fw_node.h"

int main(int argc, char **argv)
{
    return fw_node_main(argc, argv, NULL);
}
