# marionette: the two set-up commands a new user runs are `make demo` and `make test`.
# Each starts by installing only the Debian packages it needs that are missing: `make demo`
# what building and rendering need (`build-deps`), `make test` those and the test tools too
# (`deps`).

BUILD_PACKAGES := libshaderc-dev libvulkan1 mesa-vulkan-drivers vulkan-validationlayers vulkan-tools fonts-dejavu-core
# The glTF export's checks (docs/gltf.md): Node for Khronos' validator, Blender for the import.
# The window tests (docs/viewer.md): an Xvfb server and xdotool for keys and resizes.
# The Slurm test (docs/batch.md): a single-node Slurm with munge, started on loopback from a
# config under a temporary folder; procps for the `kill` that stops its daemons.
TEST_PACKAGES := nodejs npm blender python3-numpy xvfb xdotool slurm-wlm munge procps
CARGO ?= cargo

# Run apt-get directly as root, through sudo otherwise.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: build-deps deps test demo build clean views fuzz fuzz-deps fuzz-seeds

# A package also counts as present when a command of its name is (NodeSource's nodejs
# brings npm and conflicts with Debian's npm package).
# $(call install_missing,PACKAGES)
define install_missing
	@missing=""; \
	for p in $(1); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || \
	    command -v $$p >/dev/null || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then \
	  echo "deps: all Debian packages present ($(1))"; \
	else \
	  echo "deps: installing missing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	fi
endef

build-deps:
	$(call install_missing,$(BUILD_PACKAGES))

deps: build-deps
	$(call install_missing,$(TEST_PACKAGES))
	@# The validator, pinned by tests/gltf/package-lock.json.
	@[ -d tests/gltf/node_modules/gltf-validator ] || (cd tests/gltf && npm ci --no-audit --no-fund)

build: build-deps
	$(CARGO) build --release --locked

test: deps
	$(CARGO) test --release --locked

# The built-in character walking: out/demo/frame_*.png and out/demo/demo.gif.
demo: build-deps
	$(CARGO) run --release --locked -- demo

# The pictures of docs/views.md, remade from the demo character by the commands shown there:
# $(call view_shot,NAME,FLAGS) renders the demo's first frame with FLAGS as docs/views/NAME.png.
comma := ,
define view_shot
	./target/release/marionette demo --frames 1 --size 256x256 $(2) --quiet --out out/views/$(1)
	cp out/views/$(1)/frame_00000.png docs/views/$(1).png
endef

views: build-deps
	$(CARGO) build --release --locked
	mkdir -p docs/views
	$(call view_shot,dominant,--view dominant)
	$(call view_shot,weights,--view weights --bone lfemur)
	$(call view_shot,truncation,--view truncation)
	$(call view_shot,skeleton,--overlay skeleton)
	$(call view_shot,skeleton-depth,--overlay skeleton-depth)
	$(call view_shot,dqs,--skinning dqs)
	$(call view_shot,compare,--compare lbs$(comma)dqs)

# Fuzzing (docs/formats.md, "Fuzzing"); not part of `make test` or CI. Every target of
# fuzz/Cargo.toml runs FUZZ_SECONDS (default 5 minutes) from its seeds in fuzz/seeds/, on
# stable Rust through cargo-fuzz, and a table of executions and crashes ends the run:
# `FUZZ_SECONDS=60 make fuzz`, `FUZZ_TARGETS="asf gltf" make fuzz`.
FUZZ_SECONDS ?= 300
FUZZ_TARGETS ?= asf amc bvh obj pinocchio gltf manifest

fuzz-deps:
	@command -v cargo-fuzz >/dev/null || $(CARGO) install cargo-fuzz --locked

fuzz: build-deps fuzz-deps
	cd fuzz && RUSTC_BOOTSTRAP=1 $(CARGO) fuzz build -s none -a
	fuzz/run.sh $(FUZZ_SECONDS) $(FUZZ_TARGETS)

# Rewrites the generated half of the seed corpus (tests/fuzz_seeds.rs says which files).
fuzz-seeds: build-deps
	MARIONETTE_FUZZ_SEEDS=write $(CARGO) test --release --locked --test fuzz_seeds

clean:
	$(CARGO) clean
