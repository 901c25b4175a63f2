#!/bin/bash
# grid.sh TAG "params..."  : one rep, ILC off, on all six workpieces at the paper's speeds (two at a time)
cd /tmp/tune
tag=$1; shift
run(){ python3 sweep.py "$@" >/dev/null 2>&1; }
run g${tag}A A 30 1 0 - "$@" & run g${tag}B B 30 1 0 - "$@" & wait
run g${tag}C C 10 1 0 - "$@" & run g${tag}D D 20 1 0 - "$@" & wait
run g${tag}E E 10 1 0 - "$@" & run g${tag}F F 30 1 0 - "$@" & wait
