# Compiler flags shared by the host and the cross build (STYLE.md: same flags everywhere).
CC  ?= cc
CXX ?= c++
WARN := -Wall -Wextra -Werror -Wconversion -Wshadow
CORE_STD := -std=c11 -pedantic
CXX_STD := -std=c++17
CPPFLAGS_COMMON := -Ifirmware/core -I$(BUILD)/gen -MMD -MP
SAN_FLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
# CFLAGS per core configuration
CFG_host_CFLAGS := -O2 -g
CFG_o0_CFLAGS   := -O0 -g
CFG_asan_CFLAGS := -O1 -g $(SAN_FLAGS)
CFG_host_LDFLAGS :=
CFG_o0_LDFLAGS   :=
CFG_asan_LDFLAGS := $(SAN_FLAGS)
CORE_CFGS := host o0 asan
