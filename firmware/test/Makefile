# Host build and run of the C protocol core tests (firmware/common/) with gcc.
#
#   make -C firmware/test               build everything into $(BUILD) and run the tests
#   make -C firmware/test BUILD=/tmp/x  the same, building somewhere else
#   make -C firmware/test build         build only
#
# Two variants of every program: optimised (core -O2, tests -O1) in $(BUILD)/ and with
# AddressSanitizer + UndefinedBehaviorSanitizer in $(BUILD)/san/. `test` runs both test_protocol builds and the
# host driver / sketch checks. `avr` also compiles the portable sources for an ATmega328P when
# avr-gcc is installed (16-bit int: catches promotions the host would hide).

HERE := $(patsubst %/,%,$(dir $(abspath $(lastword $(MAKEFILE_LIST)))))
FIRMWARE := $(abspath $(HERE)/..)
COMMON := $(FIRMWARE)/common
VECTORS ?= $(abspath $(FIRMWARE)/../tests/vectors)
BUILD ?= $(HERE)/build

CC ?= gcc
CXX ?= g++
ifeq ($(origin CC),default)
CC := gcc
endif
ifeq ($(origin CXX),default)
CXX := g++
endif

STRICT := -std=c99 -Wall -Wextra -Werror -pedantic
# The portable core must also be clean of implicit narrowing (it runs where int is 16 bits).
STRICT_CORE := $(STRICT) -Wconversion -Wsign-conversion -Wshadow -Wcast-qual -Wstrict-prototypes
SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O0
CXXSTRICT := -std=c++11 -Wall -Wextra -Werror -pedantic

CORE_SRC := $(COMMON)/bodypad_protocol.c $(COMMON)/bodypad_node.c
CORE_HDR := $(COMMON)/bodypad_protocol.h $(COMMON)/bodypad_node.h
TEXT_SRC := $(HERE)/packet_text.c
TEXT_HDR := $(HERE)/packet_text.h $(HERE)/check.h
PROGRAMS := test_protocol c_encode c_decode c_scale

IMU_LIB := $(FIRMWARE)/sensor_node/lib/imu
DRIVER_SRC := $(IMU_LIB)/imu_mpu6050.cpp $(IMU_LIB)/imu_icm20948.cpp
DRIVER_HDR := $(wildcard $(IMU_LIB)/*.h)

.PHONY: all build test run run-san drivers sketches avr clean
all: test

build: $(addprefix $(BUILD)/,$(PROGRAMS)) $(addprefix $(BUILD)/san/,$(PROGRAMS)) \
       $(BUILD)/test_drivers $(BUILD)/san/test_drivers

$(BUILD) $(BUILD)/san $(BUILD)/obj $(BUILD)/san/obj:
	mkdir -p $@

# Core objects, compiled once per variant with the strict flags.
$(BUILD)/obj/%.o: $(COMMON)/%.c $(CORE_HDR) | $(BUILD)/obj
	$(CC) $(STRICT_CORE) -O2 -I$(COMMON) -c $< -o $@
$(BUILD)/san/obj/%.o: $(COMMON)/%.c $(CORE_HDR) | $(BUILD)/san/obj
	$(CC) $(STRICT_CORE) $(SAN) -I$(COMMON) -c $< -o $@

CORE_OBJ := $(BUILD)/obj/bodypad_protocol.o $(BUILD)/obj/bodypad_node.o
CORE_OBJ_SAN := $(BUILD)/san/obj/bodypad_protocol.o $(BUILD)/san/obj/bodypad_node.o

$(BUILD)/%: $(HERE)/%.c $(TEXT_SRC) $(TEXT_HDR) $(CORE_OBJ) | $(BUILD)
	$(CC) $(STRICT) -O1 -I$(COMMON) -I$(HERE) $< $(TEXT_SRC) $(CORE_OBJ) -o $@
$(BUILD)/san/%: $(HERE)/%.c $(TEXT_SRC) $(TEXT_HDR) $(CORE_OBJ_SAN) | $(BUILD)/san
	$(CC) $(STRICT) $(SAN) -I$(COMMON) -I$(HERE) $< $(TEXT_SRC) $(CORE_OBJ_SAN) -o $@

# IMU drivers of the sensor node against simulated register maps (C++, no Arduino headers).
$(BUILD)/test_drivers: $(HERE)/test_drivers.cpp $(DRIVER_SRC) $(DRIVER_HDR) $(CORE_OBJ) | $(BUILD)
	$(CXX) $(CXXSTRICT) -O1 -I$(COMMON) -I$(IMU_LIB) $< $(DRIVER_SRC) $(CORE_OBJ) -o $@
$(BUILD)/san/test_drivers: $(HERE)/test_drivers.cpp $(DRIVER_SRC) $(DRIVER_HDR) $(CORE_OBJ_SAN) | $(BUILD)/san
	$(CXX) $(CXXSTRICT) $(SAN) -I$(COMMON) -I$(IMU_LIB) $< $(DRIVER_SRC) $(CORE_OBJ_SAN) -o $@

# The Arduino sketches against minimal stand-ins for Arduino.h, Wire, SPI, RF24 and WiFi: checks
# that they call firmware/common and the drivers as declared (syntax and types only, not the
# libraries themselves).
SKETCH_CHECK = $(CXX) $(CXXSTRICT) -fsyntax-only -I$(HERE)/stubs -I$(COMMON) -I$(IMU_LIB)
sketches:
	$(SKETCH_CHECK) -DARDUINO_ARCH_AVR -I$(FIRMWARE)/sensor_node/src $(FIRMWARE)/sensor_node/src/main.cpp
	$(SKETCH_CHECK) -DARDUINO_ARCH_ESP32 -I$(FIRMWARE)/sensor_node/src $(FIRMWARE)/sensor_node/src/main.cpp
	$(SKETCH_CHECK) -DARDUINO_ARCH_AVR -DSENSOR_ID=7 -DIMU_PART=4 -DPIN_IMU_INT=-1 \
	  -I$(FIRMWARE)/sensor_node/src $(FIRMWARE)/sensor_node/src/main.cpp
	$(SKETCH_CHECK) -DARDUINO_ARCH_AVR -I$(FIRMWARE)/receiver/src $(FIRMWARE)/receiver/src/main.cpp
	$(SKETCH_CHECK) -DARDUINO_ARCH_ESP32 -I$(FIRMWARE)/receiver/src $(FIRMWARE)/receiver/src/main.cpp
	$(SKETCH_CHECK) -DARDUINO_ARCH_ESP32 -DIMU_PART=4 -I$(FIRMWARE)/wifi_node/src $(FIRMWARE)/wifi_node/src/main.cpp

# ASan's leak checker needs ptrace, which containers often forbid; leaks are impossible here
# anyway (nothing is allocated).
SAN_ENV := ASAN_OPTIONS=detect_leaks=0:abort_on_error=0 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

run: build
	$(BUILD)/test_protocol $(VECTORS)
	$(BUILD)/test_drivers
run-san: build
	$(SAN_ENV) $(BUILD)/san/test_protocol $(VECTORS)
	$(SAN_ENV) $(BUILD)/san/test_drivers

test: run run-san sketches

avr:
	@if command -v avr-gcc >/dev/null 2>&1; then \
	  for f in $(CORE_SRC); do \
	    echo "avr-gcc atmega328p $$f"; \
	    avr-gcc -mmcu=atmega328p -Os $(STRICT_CORE) -I$(COMMON) -c $$f -o /dev/null || exit 1; \
	  done; \
	  for f in $(DRIVER_SRC); do \
	    echo "avr-g++ atmega328p $$f"; \
	    avr-g++ -mmcu=atmega328p -Os -std=gnu++11 -Wall -Wextra -Werror -I$(COMMON) -I$(IMU_LIB) \
	      -c $$f -o /dev/null || exit 1; \
	  done; \
	else echo "avr-gcc not installed: skipped"; fi

clean:
	rm -rf $(BUILD)
