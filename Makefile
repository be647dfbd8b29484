# The two commands a newcomer runs: `make run` (the main job) and `make test`.
# Both install the Debian packages they need first (scripts/ensure-deps.sh).

CARGO ?= cargo
OUT ?= out
SEED_CALIBRATION ?= 1
SEED_EVALUATION ?= 2
TRIALS ?= 200
SEED_TRIALS ?= 1
# The faults the world draws per trial and hides from the robot (none, realistic, harsh).
FAULTS ?= realistic
# Seconds each fuzz target runs in `make fuzz`.
FUZZ_SECONDS ?= 600
# The binary is built first by `build` (cargo's progress shows on the first, slow build), then run
# quietly so that the main job's output is its own.
RUNG = $(CARGO) run --release --quiet -p rung-cli --

PREFIX ?= $(HOME)/.local
TARGET_DIR ?= $(or $(CARGO_TARGET_DIR),target)

.PHONY: deps build install run trials assist test bench paper accuracy clean fuzz fuzz-build keystore soak

deps:
	@scripts/ensure-deps.sh

build: deps
	@echo "building rung (release); the first build takes about 10 minutes on 2 cores"
	$(CARGO) build --release -p rung-cli

## `rung` on PATH for ROS 2 launch files: the binary in $(PREFIX)/bin, config/, urdf/ and launch/
## in $(PREFIX)/share/rung (the launch files' default `share`).
install: build
	install -d $(PREFIX)/bin $(PREFIX)/share/rung
	install -m 755 $(TARGET_DIR)/release/rung $(PREFIX)/bin/rung
	cp -r config urdf launch $(PREFIX)/share/rung/
	@echo "installed $(PREFIX)/bin/rung and $(PREFIX)/share/rung; ros2 launch $(PREFIX)/share/rung/launch/rung_sim_loop.launch.xml"

## The main job: autonomous ladder hooking trials in simulation (detect, estimate, plan,
## execute, judge) under the realistic faults, with the report under $(OUT)/trials (open
## index.html).
run: trials

trials: build
	$(RUNG) trials --count $(TRIALS) --seed $(SEED_TRIALS) --faults $(FAULTS) --report $(OUT)/trials

## Teleop assist in a browser against the simulated world (in process, no DDS): prints the
## URL with its token; open it, click a rung, confirm while holding the deadman. Ctrl-C stops.
ASSIST_WEB ?= 127.0.0.1:8765
SEED_ASSIST ?= 1
assist: build
	$(RUNG) assist --sim --web $(ASSIST_WEB) --seed $(SEED_ASSIST)

## The paper's experiment in simulation: calibrate on one seed, evaluate on another, print the
## accuracy table.
paper: build
	$(RUNG) simulate --preset paper-calibration --seed $(SEED_CALIBRATION) -o $(OUT)/paper-calibration
	$(RUNG) simulate --preset paper-evaluation --seed $(SEED_EVALUATION) -o $(OUT)/paper-evaluation
	$(RUNG) calibrate $(OUT)/paper-calibration -o $(OUT)/calibration.toml --plots $(OUT)
	$(RUNG) estimate $(OUT)/paper-evaluation --calibration $(OUT)/calibration.toml -o $(OUT)/paper-evaluation-results.csv

test: deps
	scripts/check-self-contained.sh
	check_urdf urdf/rung_robot.urdf
	RUNG_REQUIRE_BROWSER=1 $(CARGO) test --workspace --all-targets
	$(CARGO) test --workspace --doc
	scripts/netns-run.sh $(CARGO) test -p rung-ros-sim -p rung-cli --test dds --test dds_auth --test dds_faults --test dds_security --test dds_robot --test cyclone --test launch_dds -- --ignored --test-threads=1

## Every accuracy table of the estimator (horizontal, vertical, unseen diameters, tilts,
## intrinsics-only), on seeds the development did not use.
accuracy: deps
	scripts/accuracy-tables.sh $(OUT)/accuracy

bench: deps
	$(CARGO) bench --workspace

## Coverage-guided fuzzing (cargo fuzz, libFuzzer; fuzz/README.md): every target for
## FUZZ_SECONDS, one after another, with executions, time, crashes and corpus size per target.
## The stable toolchain takes cargo fuzz's flags with RUSTC_BOOTSTRAP=1.
fuzz-build: deps
	@command -v cargo-fuzz > /dev/null || $(CARGO) install cargo-fuzz --locked
	cd fuzz && RUSTC_BOOTSTRAP=1 $(CARGO) fuzz build --sanitizer none --debug-assertions --target-dir ../target/fuzz

fuzz: fuzz-build
	FUZZ_SECONDS=$(FUZZ_SECONDS) fuzz/run.sh

## A DDS Security keystore as SROS2 lays it out (scripts/keystore.sh, openssl): a CA, the signed
## governance (security/governance.xml), and per enclave a certificate and signed permissions
## (security/permissions/): /rung/assist, /rung/auto, /rung/sim, /rung/operator, /rung/viewer.
KEYSTORE ?= keystore
keystore:
	scripts/keystore.sh $(KEYSTORE)

## The assist node fed frames at 30 Hz for SOAK_MINUTES with its RSS and CPU over time
## (scripts/soak.sh, in the private network namespace).
SOAK_MINUTES ?= 30
soak: deps
	scripts/soak.sh $(SOAK_MINUTES)

clean:
	rm -rf $(OUT)
