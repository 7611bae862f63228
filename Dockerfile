# A reproducible machine for mirage's image diffs: Debian 12 with the Mesa
# (lavapipe) and validation-layer packages the project is tested with, and
# Rust. lavapipe's output moves with Mesa and LLVM, so captures and their
# baselines should come from the same image (docs/capture.md).
FROM debian:12

RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      ca-certificates curl build-essential pkg-config \
      mesa-vulkan-drivers vulkan-validationlayers libvulkan1 xvfb chromium \
 && rm -rf /var/lib/apt/lists/*

ENV RUSTUP_HOME=/usr/local/rustup CARGO_HOME=/usr/local/cargo PATH=/usr/local/cargo/bin:$PATH
RUN curl -sSf https://sh.rustup.rs | sh -s -- -y --profile minimal --default-toolchain 1.95.0

WORKDIR /work
# mirage --version -v prints the driver captures made here will record.
CMD ["bash"]
