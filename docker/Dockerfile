# graspd images. Build from the repository root:
#   docker build -f docker/Dockerfile --target test .            # build and run every test
#   docker build -f docker/Dockerfile -t graspd .                 # runtime image (last stage)
#   docker run --rm -p 8080:8080 graspd                           # serves the client on :8080
# See docker/README.md.

# ---- build: the toolchain and -dev packages (via scripts/setup.sh), then the build ----------
FROM debian:bookworm AS build
ENV DEBIAN_FRONTEND=noninteractive

# Node 20 and npm, for the web client (web/): taken from the official Node image (same
# Debian release) instead of a download at build time: the node binary and npm's lib folder,
# with the npm/npx links that image has.
COPY --from=node:20-bookworm-slim /usr/local/bin/node /usr/local/bin/
COPY --from=node:20-bookworm-slim /usr/local/lib/node_modules /usr/local/lib/node_modules
RUN ln -s ../lib/node_modules/npm/bin/npm-cli.js /usr/local/bin/npm \
 && ln -s ../lib/node_modules/npm/bin/npx-cli.js /usr/local/bin/npx \
 && node --version && npm --version

# The source lives at /opt/graspd: the build bakes /opt/graspd/assets in as the default asset
# folder, and the runtime stage puts the assets at that same path.
WORKDIR /opt/graspd

# Packages first, in their own layer, so that a source change does not reinstall them: the Debian
# packages of the build and the web client's npm packages (npm ci). The test stage adds chromium.
COPY scripts/setup.sh scripts/setup.sh
COPY web/package.json web/package-lock.json web/
RUN bash scripts/setup.sh

COPY . .
RUN bash scripts/build.sh \
 && bash docker/runtime-packages.sh build/server/graspd build/engine/graspd-mesh-import build/plugins/udp/graspd-fake-robot \
      build/plugins/libgraspd_driver_udp.so > /opt/runtime-packages.txt \
 && cat /opt/runtime-packages.txt

# ---- test: every test (`--target test`); `docker run` of this image runs them again ---------
FROM build AS test
# What only the tests use (chromium for tests/web), in its own layer.
RUN bash scripts/setup.sh --tests
RUN bash scripts/test.sh
CMD ["bash", "scripts/test.sh"]

# ---- runtime: graspd, its mesh importer, the udp driver plugin, graspd-fake-robot, their shared libraries, the
#      assets and the web client ------------------------------------------------------------
FROM debian:bookworm-slim AS runtime
ENV DEBIAN_FRONTEND=noninteractive
# The runtime libraries: the Debian packages that hold what the built binaries load (ldd).
COPY --from=build /opt/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && apt-get install -y --no-install-recommends $(cat /tmp/runtime-packages.txt) \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --create-home graspd
COPY --from=build /opt/graspd/build/server/graspd /usr/local/bin/graspd
COPY --from=build /opt/graspd/build/plugins/udp/graspd-fake-robot /usr/local/bin/graspd-fake-robot
# assimp in a child process, stopped after a time limit (engine/geometry/mesh_import.hpp): graspd
# looks for it where it is installed (CMAKE_INSTALL_PREFIX /usr/local).
COPY --from=build /opt/graspd/build/engine/graspd-mesh-import /usr/local/lib/graspd/graspd-mesh-import
# The plugin folder graspd looks in when installed (CMAKE_INSTALL_PREFIX /usr/local): --driver udp.
COPY --from=build /opt/graspd/build/plugins/libgraspd_driver_udp.so /usr/local/lib/graspd/plugins/
COPY --from=build /opt/graspd/assets /opt/graspd/assets
COPY --from=build /opt/graspd/web/dist /opt/graspd/web/dist
COPY docker/entrypoint.sh /usr/local/bin/graspd-entrypoint
COPY docker/healthcheck.sh /usr/local/bin/graspd-healthcheck
COPY LICENSE /opt/graspd/LICENSE
WORKDIR /opt/graspd
USER graspd
EXPOSE 8080
# `docker run IMAGE` serves the browser client and the API on 0.0.0.0:8080. Without GRASPD_TOKEN
# the entry point makes a control token and prints it with the URL to open; GRASPD_ALLOW_ORIGIN
# admits a browser behind another port mapping or host name. Other subcommands: `docker run IMAGE
# run ...`, `... scenarios`, `... fake-robot ...` (docker/README.md).
ENTRYPOINT ["graspd-entrypoint"]
CMD ["serve"]
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 CMD ["graspd-healthcheck"]
