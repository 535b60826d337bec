# lsvd: `make run` and `make test` do all the set-up on a fresh machine (see README.md).
# Bare `make` builds the C code into build/ and nothing else; the targets that run Python create
# .venv and build the Python binding themselves, as their prerequisites. `make help` lists the
# targets.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
BUILD := build

CC ?= cc
CXX ?= g++
WARN := -std=c99 -Wall -Wextra -Wpedantic -Werror -Wshadow
FW_WARN := $(WARN) -Wdouble-promotion -Wfloat-conversion
CFLAGS_FW := $(FW_WARN) -O2 -fPIC -Ifirmware/include

FW_SRC := $(wildcard firmware/src/*.c)
FW_HDR := $(wildcard firmware/include/lsvd/*.h) $(wildcard firmware/src/*.h)
FW_OBJ_F32 := $(patsubst firmware/src/%.c,$(BUILD)/f32/%.o,$(FW_SRC))
FW_OBJ_F64 := $(patsubst firmware/src/%.c,$(BUILD)/f64/%.o,$(FW_SRC))
FLOP_SRC := firmware/src/robot.c firmware/src/kinematics.c firmware/src/pose.c firmware/src/lsvd.c \
            firmware/src/controller.c firmware/src/config_check.c firmware/src/path.c \
            firmware/src/reference.c firmware/src/servo.c firmware/src/solve.c \
            firmware/src/jerk.c firmware/src/ik.c firmware/src/force.c

# sim/lsvd_bus.c is lsvd-bus's main, the socketcand bus server alone (no node): not lsvd-sim's
BUS_MAIN := sim/lsvd_bus.c
SIM_SRC := $(filter-out $(BUS_MAIN),$(wildcard sim/*.c))
SIM_HDR := $(wildcard sim/*.h)
BUS_SRC := $(BUS_MAIN) sim/socketcand.c sim/bus.c sim/cycles.c sim/json.c sim/options.c
CFLAGS_SIM := $(WARN) -O2 -D_POSIX_C_SOURCE=200809L -Ifirmware/include -Isim

# `make` alone (all) builds the C code, into build/ only: the firmware libraries in both
# precisions, the simulator, the flop counter, bench-f32 and the C tests. No virtual environment,
# no pip, no Python binding; `make build` adds those (host/lsvd/.built), and every target that runs
# Python depends on `build`, `venv` or host/lsvd/.built.
all: firmware $(BUILD)/lsvd-sim $(BUILD)/lsvd-bus $(BUILD)/lsvd-flops $(BUILD)/bench/bench-f32 ctest

.PHONY: all build firmware venv test docs run flops clean lint format compare touch ctest paper bench bench-deps cross \
        bench-urdf pin-bench \
        fuzz sanitize soak cell eds protocol m4-deps m4-test vcan-deps vcan-test ab help print-c-files arms

# One line per target (README.md's "Targets" says more).
help:
	@printf '%s\n' \
	  'make              (all) the C code into build/, nothing else: no .venv, no pip' \
	  'make all          firmware, lsvd-sim, lsvd-flops, bench-f32, ctest' \
	  'make build        all, .venv and the Python binding (host/lsvd/_kernel_*)' \
	  'make firmware     the firmware libraries, build/f32 and build/f64' \
	  'make ctest        the C tests with coverage, both precisions (build/cov)' \
	  'make venv         .venv with the project installed editable, with its dev extras' \
	  'make run          the main job: lsvd-sim + lsvd-host over CAN, the paper path for 8 s' \
	  'make test         every test, C and Python' \
	  'make lint         ruff and clang-format checks of every Python and C/C++ file' \
	  'make format       ruff format and clang-format -i on the same files' \
	  'make print-c-files  the C and C++ files that lint and format check' \
	  'make docs         every block of the docs that a target writes, again' \
	  'make flops        the flop counts, into docs/algorithm.md and README.md' \
	  'make paper        the paper Section 3 and the Zebra-0 experiment' \
	  'make compare      every method through every singularity (bench/compare)' \
	  'make touch        the irb2000 draws on a simulated table at 10 N, and hits a box (bench/touch)' \
	  'make bench        every solver side by side (bench/)' \
	  'make bench-deps   KDL and LAPACKE for make bench (apt-get, when missing)' \
	  'make bench-urdf   only make bench'"'"'s Pinocchio and IK comparisons on a real arm (BENCH_URDF)' \
	  'make pin-bench    build/bench/pin-bench: Pinocchio (C++) against lsvd_solve' \
	  'make ab           the controller step against AB_BASE (build/ab)' \
	  'make cross        the Cortex-M4F library and its checks (build/cortex-m4)' \
	  'make m4-test      the firmware on an emulated Cortex-M4F (build/m4)' \
	  'make arms         the imported arms of make flops and make m4-test (build/arm)' \
	  'make m4-deps      the Arm compiler and QEMU for m4-test (apt-get, when missing)' \
	  'make vcan-test    the CAN link on SocketCAN in a QEMU machine (build/vm)' \
	  'make vcan-deps    QEMU, busybox and can-utils for vcan-test (apt-get, when missing)' \
	  'make sanitize     ASan/UBSan builds under the C and end-to-end tests (build/sanitize)' \
	  'make fuzz         the libFuzzer harnesses, FUZZ_SECONDS each (build/fuzz)' \
	  'make soak         ten minutes of simulator and host: bounded memory and descriptors' \
	  'make protocol     the DBC, the C tables and the EDS from host/lsvd/wire.py' \
	  'make eds          the same (the EDS follows from the others)' \
	  'make cell         three arms on one socketcand bus for 60 s, and the SYNC round trip' \
	  'make clean        remove what the build made (not .venv)' \
	  'make help         this list'

# Optional extras, installed by the targets that need them (not by make test).
APT_INSTALL = DEBIAN_FRONTEND=noninteractive apt-get install -y -qq
# The headers are the targets: make installs the packages only when a header is missing, and as
# order-only prerequisites of the binaries their dates never cause a relink.
BENCH_HEADERS := /usr/include/kdl/chainiksolvervel_pinv.hpp /usr/include/lapacke.h
$(BENCH_HEADERS) &:
	@echo "== installing liborocos-kdl-dev liblapacke-dev (apt-get)"
	apt-get update -qq && $(APT_INSTALL) liborocos-kdl-dev liblapacke-dev
bench-deps: | $(BENCH_HEADERS)

BENCH_CFLAGS := -std=c99 -O2 -Wall -Wextra -Werror -D_POSIX_C_SOURCE=200809L -Ifirmware/include -Isim
$(BUILD)/bench/bench-f32: bench/bench.c sim/cycles.c $(BUILD)/f32/libfirmware.a
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) bench/bench.c sim/cycles.c $(BUILD)/f32/libfirmware.a -lm -o $@
$(BUILD)/bench/bench-f64: bench/bench.c sim/cycles.c $(BUILD)/f64/libfirmware.a | $(BENCH_HEADERS)
	@mkdir -p $(@D)
	$(CC) $(BENCH_CFLAGS) -DLSVD_REAL_DOUBLE -DWITH_LAPACKE bench/bench.c sim/cycles.c \
	    $(BUILD)/f64/libfirmware.a -llapacke -lm -o $@
$(BUILD)/bench/kdl-bench: bench/kdl_bench.cpp sim/cycles.c $(BUILD)/f64/libfirmware.a | $(BENCH_HEADERS)
	@mkdir -p $(@D)
	$(CXX) -std=c++17 -O2 -Wall -Wextra -DLSVD_REAL_DOUBLE -Ifirmware/include -Isim \
	    -I/usr/include/eigen3 bench/kdl_bench.cpp -x c sim/cycles.c -x none \
	    $(BUILD)/f64/libfirmware.a -lorocos-kdl -lm -o $@

# Pinocchio's C++ API from the wheels of the dev extra (pin, and the header-only cmeel-eigen and
# cmeel-urdfdom-headers; boost, urdfdom and console_bridge come with pin): the venv installs them,
# nothing from apt. The defines are the ones the wheel's library was built with.
PIN_PREFIX = $$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/cmeel.prefix
PIN_DEFS := -DPINOCCHIO_WITH_URDFDOM -DBOOST_MPL_LIMIT_LIST_SIZE=30 \
            -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
PIN_LIBS := -lpinocchio_parsers -lpinocchio_default -lurdfdom_model -lconsole_bridge \
            -lboost_filesystem -lboost_serialization
$(BUILD)/bench/pin-bench: bench/pin_bench.cpp sim/cycles.c $(BUILD)/f64/libfirmware.a \
                          | $(VENV)/.installed
	@mkdir -p $(@D)
	P=$(PIN_PREFIX) && $(CXX) -std=c++17 -O3 -Wall -Wextra -DLSVD_REAL_DOUBLE $(PIN_DEFS) \
	    -Ifirmware/include -Isim -isystem $$P/include -isystem $$P/include/eigen3 \
	    -isystem $$P/include/urdfdom_headers bench/pin_bench.cpp -x c sim/cycles.c -x none \
	    $(BUILD)/f64/libfirmware.a -L$$P/lib -Wl,-rpath,$$P/lib $(PIN_LIBS) -lm -o $@
pin-bench: $(BUILD)/bench/pin-bench

# The working tree's controller step against AB_BASE's (a revision, HEAD, or a directory with a
# firmware/ tree), both firmware builds in one process (bench/ab.py): the median of alternating
# chunks' B/A ratios, per robot (AB_ROBOTS); AB_ARGS passes more (--pairs, --chunk, --out).
AB_BASE ?= HEAD
AB_ROBOTS ?= irb2000,puma560
ab: venv
	$(PY) bench/ab.py --base $(AB_BASE) --robots $(AB_ROBOTS) --cc "$(CC)" --cflags "$(CFLAGS_FW)" \
	    $(AB_ARGS)

# The firmware for a Cortex-M4F: static libraries (the full one and the product one, below), code
# size, stack usage, no heap or stdio, in build/cortex-m4/report.json. DOCS=1 also writes bench/cross.json and docs/benchmarks.md's block
# (to commit); without it nothing tracked changes.
ARM_CC ?= arm-none-eabi-gcc
ARM_FLAGS := -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -mthumb -std=c99 -ffreestanding \
             $(filter-out -std=c99,$(FW_WARN)) -O2 -ffunction-sections -fdata-sections \
             -fno-math-errno -fstack-usage -fcallgraph-info=su -Ifirmware/include
# The product library, libfirmware-product.a, is the firmware built with -DLSVD_PRODUCT: the local
# inverse alone, without the comparison solvers (controller.h); its objects, call graph and link
# check are in build/cortex-m4/product, and the report gives both libraries side by side.
# $(call cross_library,DIR,LIBRARY,EXTRA FLAGS): compile, archive, link-check in DIR.
CROSS := $(BUILD)/cortex-m4
define cross_library
	@mkdir -p $(1)
	cd $(1) && for f in $(FW_SRC); do \
	    $(ARM_CC) $(subst -Ifirmware,-I$(CURDIR)/firmware,$(ARM_FLAGS)) $(3) -c $(CURDIR)/$$f \
	    || exit 1; done
	arm-none-eabi-ar rcs $(2) $(1)/*.o
	cd $(1) && $(ARM_CC) $(subst -Ifirmware,-I$(CURDIR)/firmware,$(ARM_FLAGS)) $(3) \
	    -o link-check.elf $(CURDIR)/firmware/tools/link_check.c -Wl,--gc-sections $(abspath $(2)) \
	    -specs=nano.specs -specs=nosys.specs -lm
	@rm -f $(1)/link_check.su $(1)/link_check.ci
endef
cross: venv
	@command -v $(ARM_CC) >/dev/null || { echo "== installing gcc-arm-none-eabi (apt-get)"; \
	    apt-get update -qq && $(APT_INSTALL) gcc-arm-none-eabi libnewlib-arm-none-eabi; }
	@rm -rf $(CROSS)
	$(call cross_library,$(CROSS),$(CROSS)/libfirmware.a,)
	$(call cross_library,$(CROSS)/product,$(CROSS)/libfirmware-product.a,-DLSVD_PRODUCT)
	$(PY) -m lsvd.tools.cross $(CROSS) $(if $(DOCS),--docs,)


# The imported arms of the benchmarks (host/lsvd/tools/arm.py): the KUKA KR 16-2 of rtb-data's
# URDF (a dev dependency), floor- and ceiling-mounted, imported by `lsvd-robot import` into
# build/arm/ (robot files, docs/robot-file.md), and arms.h, their robots as C data that the
# emulated Cortex-M4F compiles in. `make flops` and `make m4-test` count and run them beside the
# presets; nothing of it is tracked. `make arms` makes them alone.
ARM := $(BUILD)/arm
ARM_FILES := $(ARM)/kr16_2.json $(ARM)/kr16_2-ceiling.json
ARM_IMPORTER := host/lsvd/importer.py host/lsvd/family.py host/lsvd/urdf.py host/lsvd/robotfile.py \
                host/lsvd/robot_cli.py
$(ARM)/kr16_2.json: $(ARM_IMPORTER) | venv host/lsvd/.built
	@mkdir -p $(@D)
	$(VENV)/bin/lsvd-robot import "$$($(PY) -m lsvd.tools.arm urdf)" -o $@
$(ARM)/kr16_2-ceiling.json: $(ARM_IMPORTER) | venv host/lsvd/.built
	@mkdir -p $(@D)
	$(VENV)/bin/lsvd-robot import "$$($(PY) -m lsvd.tools.arm urdf)" --mount ceiling -o $@
$(ARM)/arms.h: $(ARM_FILES) host/lsvd/tools/arm.py
	$(PY) -m lsvd.tools.arm header -o $@ $(ARM_FILES)
arms: $(ARM)/arms.h

# The firmware on an emulated Cortex-M4F (QEMU's mps2-an386): the paper's and the Zebra-0's
# scenarios, the kr5's and the imported arms' (the paper's path from their homes, build/arm/)
# compared with the host's float build, instructions per call, stack high-water marks
# (firmware/tools/m4/), in build/m4/report.json; DOCS=1 also writes bench/m4.json and the blocks
# of docs/platforms.md and README.md (to commit). The firmware's objects are compiled exactly as
# `make cross` compiles them.
# Installs gcc-arm-none-eabi, libnewlib-arm-none-eabi and qemu-system-arm with apt-get when they
# are missing.
M4 := $(BUILD)/m4
M4_FW_FLAGS := $(filter-out -fstack-usage -fcallgraph-info=su,$(ARM_FLAGS))
M4_FLAGS := $(filter-out -ffreestanding,$(M4_FW_FLAGS))
m4-deps:
	@command -v $(ARM_CC) >/dev/null && command -v qemu-system-arm >/dev/null || { \
	    echo "== installing gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm (apt-get)"; \
	    apt-get update -qq && $(APT_INSTALL) gcc-arm-none-eabi libnewlib-arm-none-eabi \
	    qemu-system-arm; }
$(M4)/lsvd-m4.elf: firmware/tools/m4/main.c firmware/tools/m4/startup.c firmware/tools/m4/link.ld \
                   firmware/tools/arm.h $(ARM)/arms.h $(FW_SRC) $(FW_HDR) | m4-deps
	@rm -rf $(M4)/fw && mkdir -p $(M4)/fw
	cd $(M4)/fw && for f in $(FW_SRC); do \
	    $(ARM_CC) $(subst -Ifirmware,-I$(CURDIR)/firmware,$(M4_FW_FLAGS)) -c $(CURDIR)/$$f \
	    || exit 1; done
	$(ARM_CC) $(subst -Ifirmware,-I$(CURDIR)/firmware,$(M4_FLAGS)) -nostartfiles \
	    --specs=rdimon.specs -T firmware/tools/m4/link.ld -Wl,--gc-sections \
	    -Ifirmware/tools -I$(ARM) firmware/tools/m4/startup.c firmware/tools/m4/main.c \
	    $(M4)/fw/*.o -lm -o $@
m4-test: venv host/lsvd/.built $(M4)/lsvd-m4.elf
	timeout 300 qemu-system-arm -M mps2-an386 -nographic -semihosting -icount shift=3 \
	    -kernel $(M4)/lsvd-m4.elf > $(M4)/output.txt
	$(PY) -m lsvd.tools.m4 $(M4) $(addprefix --arm ,$(ARM_FILES)) $(if $(DOCS),--docs,)

# libFuzzer harnesses (clang, installed with apt-get when missing), FUZZ_SECONDS each. The seeds
# in fuzz/corpus are read; what the fuzzer finds goes to build/fuzz/corpus (the first directory)
# and a crashing input to build/fuzz/fuzz_NAME-crash-*, so a run leaves the checkout as it was.
FUZZ_SECONDS ?= 20
# robotfile: the simulator's robot file reader, inputs up to 4096 bytes (a robot file's size)
FUZZ_HARNESSES := codec controller socketcand socketcand_client node robotfile
CLANG ?= clang
FUZZ_FLAGS := -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
              -D_POSIX_C_SOURCE=200809L -Ifirmware/include -Isim
fuzz:
	@command -v $(CLANG) >/dev/null || { echo "== installing clang (apt-get)"; \
	    apt-get update -qq && $(APT_INSTALL) clang; }
	@mkdir -p $(BUILD)/fuzz $(addprefix $(BUILD)/fuzz/corpus/,$(FUZZ_HARNESSES))
	$(CLANG) $(FUZZ_FLAGS) fuzz/fuzz_codec.c $(FW_SRC) -lm -o $(BUILD)/fuzz/fuzz_codec
	$(CLANG) $(FUZZ_FLAGS) fuzz/fuzz_controller.c $(FW_SRC) -lm -o $(BUILD)/fuzz/fuzz_controller
	$(CLANG) $(FUZZ_FLAGS) fuzz/fuzz_node.c $(FW_SRC) -lm -o $(BUILD)/fuzz/fuzz_node
	$(CLANG) $(FUZZ_FLAGS) -DSOCKETCAND_FUZZ fuzz/fuzz_socketcand.c sim/socketcand.c sim/bus.c \
	    sim/cycles.c $(FW_SRC) -lm \
	    -o $(BUILD)/fuzz/fuzz_socketcand
	$(CLANG) $(FUZZ_FLAGS) -DSOCKETCAND_CLIENT_FUZZ fuzz/fuzz_socketcand_client.c \
	    sim/socketcand_client.c sim/bus.c sim/cycles.c -o $(BUILD)/fuzz/fuzz_socketcand_client
	$(CLANG) $(FUZZ_FLAGS) fuzz/fuzz_robotfile.c sim/robotfile.c $(FW_SRC) -lm \
	    -o $(BUILD)/fuzz/fuzz_robotfile
	set -o pipefail; for h in $(FUZZ_HARNESSES); do \
	    echo "== fuzz_$$h for $(FUZZ_SECONDS) s"; \
	    len=512; [ $$h = robotfile ] && len=4096; \
	    $(BUILD)/fuzz/fuzz_$$h -max_total_time=$(FUZZ_SECONDS) -max_len=$$len -print_final_stats=1 \
	        -artifact_prefix=$(BUILD)/fuzz/fuzz_$$h- \
	        $(BUILD)/fuzz/corpus/$$h fuzz/corpus/$$h 2>&1 | grep -E "^(#[0-9]+ +DONE|stat::number_of_executed_units|==|SUMMARY)" \
	        || exit 1; done

# Firmware and simulator under AddressSanitizer + UndefinedBehaviorSanitizer; the C tests and the
# simulator's end-to-end tests run against that build.
SAN_FLAGS := -g -O1 -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
sanitize: build
	@mkdir -p $(BUILD)/sanitize
	$(CC) $(FW_WARN) $(SAN_FLAGS) -Ifirmware/include $(C_TESTS) $(FW_SRC) -lm \
	    -o $(BUILD)/sanitize/test_kernel
	$(CC) $(FW_WARN) $(SAN_FLAGS) -DLSVD_REAL_DOUBLE -Ifirmware/include $(C_TESTS) \
	    $(FW_SRC) -lm -o $(BUILD)/sanitize/test_kernel_f64
	$(CC) $(CFLAGS_SIM) $(SAN_FLAGS) $(SIM_SRC) $(FW_SRC) -lm -o $(BUILD)/sanitize/lsvd-sim
	$(CC) $(CFLAGS_SIM) $(SAN_FLAGS) $(BUS_SRC) -o $(BUILD)/sanitize/lsvd-bus
	$(BUILD)/sanitize/test_kernel | tail -1
	$(BUILD)/sanitize/test_kernel_f64 | tail -1
	LSVD_SIM=$(CURDIR)/$(BUILD)/sanitize/lsvd-sim LSVD_BUS=$(CURDIR)/$(BUILD)/sanitize/lsvd-bus \
	    $(PY) -m pytest -q tests/test_sim.py \
	    tests/test_can.py tests/test_hardening.py tests/test_safety.py tests/test_canopen.py \
	    tests/test_cell.py

# Every solver side by side on the same inputs; the control cycle; the realtime scheduler.
# The real arm of the Pinocchio and IK comparisons (lsvd-bench --urdf): a URDF of rtb-data, a
# package of the dev extra, by its path in the package (BENCH_URDF=PATH takes any other file).
BENCH_ARM ?= xacro/kuka_description/kuka_kr16/urdf/kr16_2.urdf
BENCH_URDF ?= $$($(PY) -c 'import pathlib, rtbdata; print(pathlib.Path(rtbdata.__file__).parent)')/$(BENCH_ARM)
bench: build $(BUILD)/bench/bench-f32 $(BUILD)/bench/bench-f64 $(BUILD)/bench/kdl-bench \
       $(BUILD)/bench/pin-bench
	$(VENV)/bin/lsvd-bench --robot irb2000 --out bench --urdf $(BENCH_URDF)
	$(VENV)/bin/lsvd-bench --robot puma560 --out bench/puma560

# The --urdf comparisons alone (Pinocchio's velocity inverse, lsvd_ik against Pinocchio's CLIK
# and ikpy), into bench/results.json's sections and their blocks; the rest of the file is kept.
bench-urdf: build $(BUILD)/bench/pin-bench
	$(VENV)/bin/lsvd-bench --out bench --urdf $(BENCH_URDF) --urdf-only

$(VENV)/.installed: pyproject.toml
	@echo "== creating $(VENV) and installing the project (pyproject.toml)"
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $@

venv: $(VENV)/.installed

$(BUILD)/f32/%.o: firmware/src/%.c $(FW_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -c $< -o $@

$(BUILD)/f64/%.o: firmware/src/%.c $(FW_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_FW) -DLSVD_REAL_DOUBLE -c $< -o $@

$(BUILD)/f32/libfirmware.a: $(FW_OBJ_F32)
	ar rcs $@ $^

$(BUILD)/f64/libfirmware.a: $(FW_OBJ_F64)
	ar rcs $@ $^

firmware: $(BUILD)/f32/libfirmware.a $(BUILD)/f64/libfirmware.a

# The simulator links the float firmware, as a Cortex-M4F would run it.
$(BUILD)/lsvd-sim: $(SIM_SRC) $(SIM_HDR) $(BUILD)/f32/libfirmware.a
	$(CC) $(CFLAGS_SIM) $(SIM_SRC) $(BUILD)/f32/libfirmware.a -lm -o $@

# The bus server alone: the simulator's socketcand server with no node (docs/can.md, a cell).
$(BUILD)/lsvd-bus: $(BUS_SRC) $(SIM_HDR)
	@mkdir -p $(@D)
	$(CC) $(CFLAGS_SIM) $(BUS_SRC) -o $@

$(BUILD)/lsvd-flops: firmware/tools/flops.cpp firmware/tools/flop_count.hpp firmware/tools/arm.h \
                     $(FLOP_SRC) $(FW_HDR)
	@mkdir -p $(@D)
	$(CXX) -std=c++17 -O1 -Wall -Wextra -Werror -include flop_count.hpp -Ifirmware/include -Ifirmware/tools \
	    firmware/tools/flops.cpp -x c++ $(FLOP_SRC) -o $@

# C-level tests of every kernel branch, built with coverage instrumentation (both precisions).
C_TESTS := tests/c/test_kernel.c tests/c/test_node.c tests/c/test_pose.c tests/c/test_jerk.c \
           tests/c/test_mount.c tests/c/test_ik.c tests/c/test_store.c tests/c/test_force.c
$(BUILD)/cov/%/test_kernel: $(C_TESTS) tests/c/check.h $(FW_SRC) $(FW_HDR)
	@mkdir -p $(@D)
	cd $(@D) && $(CC) $(FW_WARN) -O0 --coverage $(if $(filter f64,$*),-DLSVD_REAL_DOUBLE,) \
	    -I$(CURDIR)/firmware/include $(addprefix $(CURDIR)/,$(C_TESTS)) \
	    $(addprefix $(CURDIR)/,$(FW_SRC)) -lm -o test_kernel

ctest: $(BUILD)/cov/f32/test_kernel $(BUILD)/cov/f64/test_kernel

# The Python extension modules (cffi, API mode) link the firmware libraries built above.
host/lsvd/.built: $(FW_SRC) $(FW_HDR) host/lsvd/_build.py \
                  host/lsvd/_binding.c $(VENV)/.installed
	$(PY) host/lsvd/_build.py
	touch $@

# The C code, .venv and the Python binding: what the targets that run Python need.
build: all host/lsvd/.built

# The flop counts (firmware/tools/flops.cpp), the imported arms' beside the presets', written into
# docs/algorithm.md and README.md (host/lsvd/tools/flops.py); exit status 3, after writing, while
# a whole cycle is above its goal.
FLOPS_ARMS = $(addprefix --arm ,$(ARM_FILES))
flops: $(BUILD)/lsvd-flops venv $(ARM_FILES)
	$(PY) -m lsvd.tools.flops --exe $(BUILD)/lsvd-flops $(FLOPS_ARMS) --docs

# TEST_JOBS pytest workers (pytest-xdist), each taking whole test files
TEST_JOBS ?= 2
test: build
	$(PY) -m pytest -q -n $(TEST_JOBS) --dist loadfile

# Every block of the docs written by a make target, written again without measuring anything
# that cannot be repeated: the flop counts, the sizes of the firmware's state, the bus load of a
# cycle (docs/can.md) and the paper's
# deterministic runs afresh, the timings, the Cortex-M4F's figures and the benchmarks from their
# committed results files (bench/*.json, each with the firmware revision it was measured at;
# host/lsvd/tools/results.py).
docs: build $(ARM_FILES)
	$(PY) -m lsvd.tools.flops --exe $(BUILD)/lsvd-flops $(FLOPS_ARMS) --docs > /dev/null || [ $$? -eq 3 ]
	$(PY) -m lsvd.tools.sizes --docs > /dev/null
	$(PY) -m lsvd.tools.busload --docs > /dev/null
	$(VENV)/bin/lsvd-paper --sim $(BUILD)/lsvd-sim --out $(BUILD)/paper --docs --no-realtime
	$(PY) -m lsvd.tools.results
	$(VENV)/bin/lsvd-run --sim $(BUILD)/lsvd-sim --out $(BUILD)/run --sync --docs > /dev/null
	$(PY) -m lsvd.tools.touch --sim $(BUILD)/lsvd-sim --out $(BUILD)/touch --docs > /dev/null

# Every C and C++ file of the checkout, tracked or new, but for the ignored ones (the cffi sources
# that host/lsvd/_build.py generates), in the style of .clang-format: the one list that `make lint`,
# `make format` and tests/test_style.py (through print-c-files) use. Expanded only by the targets
# that use it.
C_FILES = $(sort $(wildcard $(shell git ls-files --cached --others --exclude-standard \
    -- '*.c' '*.h' '*.cpp' '*.hpp')))
print-c-files:
	@printf '%s\n' $(C_FILES)

# ruff finds every Python file of the repository itself, from pyproject.toml's [tool.ruff]
# (excludes and cache there); tests/test_style.py runs the same commands.
lint: venv
	@[ -n "$(C_FILES)" ] || { echo "lint: git ls-files lists no C file (not a git checkout?)"; exit 1; }
	$(VENV)/bin/ruff check
	$(VENV)/bin/ruff format --check
	$(VENV)/bin/clang-format --dry-run --Werror $(C_FILES)

format: venv
	$(VENV)/bin/ruff format
	$(VENV)/bin/clang-format -i $(C_FILES)

# The main job: simulator (socketcand on a free loopback port) + lsvd-host streaming the paper's
# path for 8 s in realtime. SOCKETCAN=vcan0 uses SocketCAN instead, where the kernel has it;
# HEARTBEAT_MS=N sets the node's heartbeat period (100; the host gives up after three); SYNC=1
# drives the simulator by SYNC (lsvd-run --sync): one control cycle per SYNC the host sends, so
# the joint commands are the same however fast or loaded the machine is (make vcan-test runs it
# so inside its emulated machine). ROBOT=NAME runs a preset, ROBOT=arm.json a robot file
# (lsvd-robot import; docs/robot-file.md).
run: build
	@echo "== lsvd-sim + lsvd-host over CAN: the paper's path, 8 s, $(if $(filter-out 0,$(SYNC)),SYNC-driven,140 Hz)"
	$(VENV)/bin/lsvd-run --sim $(BUILD)/lsvd-sim --out out $(if $(SOCKETCAN),--socketcan $(SOCKETCAN),) \
	    $(if $(ROBOT),$(if $(filter %.json,$(ROBOT)),--robot-file $(ROBOT),--robot $(ROBOT)),) \
	    $(if $(HEARTBEAT_MS),--heartbeat-ms $(HEARTBEAT_MS),) $(if $(filter-out 0,$(SYNC)),--sync,)

# The paper's Section 3 (lsvd and dlsi, Fig. 5) and the Zebra-0 experiment, on the simulated
# clock (deterministic: docs/simulator.md's figures) and the Zebra-0 again in realtime (its
# timings: bench/paper.json, with the firmware revision, and their block).
paper: build
	$(VENV)/bin/lsvd-paper --sim $(BUILD)/lsvd-sim --out out --docs

# Every method through the shoulder, elbow and wrist singularities of four arms (lsvd-compare):
# bench/compare/compare.json, a PNG per scenario, the table of docs/compare.md.
compare: build
	$(VENV)/bin/lsvd-compare --sim $(BUILD)/lsvd-sim --out bench/compare --docs

# The touch demonstration: the irb2000 draws a stroke on a simulated table with the z
# axis force-controlled at 10 N, on a 1e4 and a 1e5 N/m table, and runs into a box with the force
# guard on (host/lsvd/tools/touch.py): bench/touch/touch.json, a PNG per run, docs/touch.md's block.
touch: build
	$(PY) -m lsvd.tools.touch --sim $(BUILD)/lsvd-sim --out bench/touch --docs

clean:
	rm -rf $(BUILD) out host/lsvd/_kernel_* host/lsvd/.built .pytest_cache

# Ten minutes (SOAK_SECONDS) of the simulator and lsvd-host over socketcand in realtime: fails
# when the resident memory or the open descriptors of either grow (tests/soak.py).
SOAK_SECONDS ?= 600
soak: build
	$(PY) tests/soak.py --seconds $(SOAK_SECONDS) --out out/soak.json

# A cell of three arms on one socketcand bus (lsvd-bus, three lsvd-sim clients in realtime, one
# lsvd-host run of the three nodes) for CELL_SECONDS, and the SYNC round trip over socketcand with
# and without tcp_tune (host/lsvd/tools/cell.py): build/cell/report.json; DOCS=1 also writes
# bench/cell.json and docs/can.md's block (to commit).
CELL_SECONDS ?= 60
cell: build
	$(PY) -m lsvd.tools.cell --sim $(BUILD)/lsvd-sim --bus $(BUILD)/lsvd-bus \
	    --seconds $(CELL_SECONDS) --out $(BUILD)/cell $(if $(DOCS),--docs,)

# The protocol's files from its one description (host/lsvd/wire.py): the DBC and the firmware's
# tables (lsvd.tools.protocol), then, from the firmware built with them, the EDS; the bus load
# block of docs/can.md (lsvd.tools.busload). tests/test_protocol.py checks that the committed
# files are what this writes.
protocol: venv
	$(PY) -m lsvd.tools.protocol
	$(MAKE) build
	$(VENV)/bin/lsvd-host eds -o firmware/lsvd.eds
	$(PY) -m lsvd.tools.busload --docs > /dev/null
eds: protocol

# The CAN link on a real Linux SocketCAN bus, in a virtual machine (tests/vcan/run.py): QEMU with
# Debian's stock kernel (apt-get download) and a busybox initramfs. Installs qemu-system-x86,
# busybox-static and can-utils with apt-get when they are missing.
vcan-deps:
	@command -v qemu-system-x86_64 >/dev/null && command -v candump >/dev/null && \
	    dpkg -s busybox-static >/dev/null 2>&1 || { \
	    echo "== installing qemu-system-x86 busybox-static can-utils (apt-get)"; \
	    apt-get update -qq && $(APT_INSTALL) qemu-system-x86 busybox-static can-utils; }
vcan-test: build vcan-deps
	$(PY) tests/vcan/run.py
