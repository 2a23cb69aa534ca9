# demlabd and the demlab CLI on Debian 12, in two stages (docs/operations.md, section 9):
#   build    compilers, CMake, node/npm and the -dev packages of a Release build (no tests,
#            no benchmarks, so none of scripts/setup's Chromium, Slurm, LAMMPS, GoogleTest)
#   runtime  debian:bookworm-slim with the two binaries, the libraries they link, bash for the
#            entrypoint, and the non-root user demlab (UID 10001)
# Build from the repository root (the compose file does this):
#   docker build -f docker/Dockerfile -t demlab:local .
# .dockerignore keeps build trees, node_modules, .deps and data out of the context. .git stays
# in it: the code version that /v1/health and every payload record comes from `git describe`
# (cmake/code_version.cmake); without .git it is "unknown".
# Checked without a Docker daemon by scripts/check-deploy (hadolint where installed).

FROM debian:bookworm-slim AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ARG DEBIAN_FRONTEND=noninteractive
# The build requirements of CMakeLists.txt: g++ (and gcc: FindHDF5's C component), CMake,
# Eigen, Boost headers, nlohmann-json, SQLite, OpenSSL (libcrypto), HDF5, CLI11; python3-yaml
# embeds proto/openapi.yaml; node/npm bundle the dashboard (client/web); git gives the code
# version. scripts/check-deploy fails when scripts/setup has a -dev package this list lacks.
# valijson is header-only: unpacked from its .deb as scripts/setup does, because installing it
# pulls in Qt and Poco. Versions are Debian 12's (a stable release only takes fixes), so they
# are not pinned here: pins would break the build at every point release.
WORKDIR /tmp/valijson
# hadolint ignore=DL3008
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      ca-certificates g++ cmake make pkg-config git python3 python3-yaml \
      libeigen3-dev libboost-dev nlohmann-json3-dev libsqlite3-dev libssl-dev libhdf5-dev \
      libcli11-dev \
      nodejs npm \
 && apt-get download libvalijson-dev \
 && dpkg -x libvalijson-dev_*.deb /opt/valijson \
 && rm -f libvalijson-dev_*.deb \
 && rm -rf /var/lib/apt/lists/*

# The dashboard's npm packages first (package-lock.json pins them), so that editing C++ reuses
# this layer. Debian's node is 18: npm warns that playwright-core (tests only) wants 20; the
# bundler, esbuild, runs on 18.
WORKDIR /src/client/web
COPY client/web/package.json client/web/package-lock.json ./
RUN npm ci --no-audit --no-fund --loglevel=error

WORKDIR /src
COPY . .
RUN cmake -S . -B /tmp/build -DCMAKE_BUILD_TYPE=Release \
      -DDEMLAB_BUILD_TESTS=OFF -DDEMLAB_BUILD_BENCH=OFF -DCMAKE_PREFIX_PATH=/opt/valijson/usr \
 && cmake --build /tmp/build -j"$(nproc)" --target demlabd demlab \
 && cmake --install /tmp/build --prefix /opt/demlab --strip \
 && /opt/demlab/bin/demlabd --help | sed -n 1p

FROM debian:bookworm-slim AS runtime
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ARG DEBIAN_FRONTEND=noninteractive
# What `readelf -d` lists as NEEDED for demlabd and demlab: libsqlite3, libcrypto (libssl3),
# libhdf5_serial (which brings libcurl, libaec, zlib...), libstdc++, libgcc_s, libc
# (scripts/check-deploy compares this list with the binaries of build/). No curl, no compiler:
# the HEALTHCHECK uses bash.
# hadolint ignore=DL3008
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      libsqlite3-0 libssl3 libhdf5-103-1 libstdc++6 libgcc-s1 \
 && rm -rf /var/lib/apt/lists/* \
 && groupadd --gid 10001 demlab \
 && useradd --no-log-init --no-create-home --uid 10001 --gid demlab --home-dir /var/lib/demlab \
      --shell /usr/sbin/nologin demlab \
 && install -d -o demlab -g demlab -m 0750 /var/lib/demlab /var/lib/demlab/data
COPY --from=build /opt/demlab/bin/demlabd /opt/demlab/bin/demlab /usr/local/bin/
# (--chmod needs BuildKit, Docker's default builder since Engine 23 and compose v2's.)
COPY --chmod=0755 docker/entrypoint.sh /usr/local/bin/demlab-entrypoint

USER demlab
WORKDIR /var/lib/demlab
# The data directory (catalog.sqlite, payloads/, checkpoints/, assemblies/) is a volume.
# demlabd reads these variables (command line > config file > DEMLAB_*), so in the container
# `demlabd user add bob` needs no --data.
# In a container demlabd must listen beyond loopback, which it allows only once a user exists:
# `demlab-entrypoint init` (compose's `init` service) creates the first admin.
ENV DEMLAB_DATA=/var/lib/demlab/data \
    DEMLAB_ADDRESS=0.0.0.0 \
    DEMLAB_PORT=8080
VOLUME ["/var/lib/demlab/data"]
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
  CMD ["demlab-entrypoint", "health"]
# SIGTERM drains (running jobs checkpoint and go back to the queue): give it time
# (docker stop -t 120; compose: stop_grace_period).
STOPSIGNAL SIGTERM
ENTRYPOINT ["demlab-entrypoint"]
CMD ["serve"]
