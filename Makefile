# marionette: the two set-up commands a new user runs are `make demo` and `make test`.
# Both start with `deps`, which installs only the Debian packages that are missing.

DEBIAN_PACKAGES := libshaderc-dev libvulkan1 mesa-vulkan-drivers vulkan-validationlayers vulkan-tools fonts-dejavu-core
CARGO ?= cargo

# Run apt-get directly as root, through sudo otherwise.
SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: deps test demo build clean

deps:
	@missing=""; \
	for p in $(DEBIAN_PACKAGES); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -z "$$missing" ]; then \
	  echo "deps: all Debian packages present ($(DEBIAN_PACKAGES))"; \
	else \
	  echo "deps: installing missing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	fi

build: deps
	$(CARGO) build --release --locked

test: deps
	$(CARGO) test --release --locked

# The built-in character walking: out/demo/frame_*.png and out/demo/demo.gif.
demo: deps
	$(CARGO) run --release --locked -- demo

clean:
	$(CARGO) clean
