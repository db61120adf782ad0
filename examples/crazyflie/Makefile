# Out-of-tree build of the neuroquad controller for the Crazyflie 2.x firmware.
#
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware cf2_defconfig
#   make CRAZYFLIE_BASE=/path/to/crazyflie-firmware -j4
#
# (see README.md). The firmware's tools/make/oot.mk does the build with the Kbuild files here.
CRAZYFLIE_BASE ?= ../../../crazyflie-firmware

# This repository's root, for the Rust crate and its header.
export NQ_ROOT := $(abspath ../..)

OOT_CONFIG := $(PWD)/app-config

include $(CRAZYFLIE_BASE)/tools/make/oot.mk
