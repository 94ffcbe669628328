# graspd images. Build from the repository root:
#   docker build -f docker/Dockerfile --target test .            # build and run every test
#   docker build -f docker/Dockerfile -t graspd .                 # runtime image (last stage)
#   docker run --rm graspd                                        # the fig12 headless run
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
# packages (chromium too, for the browser tests) and the web client's npm packages (npm ci).
COPY scripts/setup.sh scripts/setup.sh
COPY web/package.json web/package-lock.json web/
RUN bash scripts/setup.sh

COPY . .
RUN bash scripts/build.sh \
 && bash docker/runtime-packages.sh build/server/graspd > /opt/runtime-packages.txt \
 && cat /opt/runtime-packages.txt

# ---- test: every test (`--target test`); `docker run` of this image runs them again ---------
FROM build AS test
RUN bash scripts/test.sh
CMD ["bash", "scripts/test.sh"]

# ---- runtime: the graspd binary, its shared libraries, the assets and the web client -------
FROM debian:bookworm-slim AS runtime
ENV DEBIAN_FRONTEND=noninteractive
# The runtime libraries: the Debian packages that hold what the built binary loads (ldd).
COPY --from=build /opt/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && apt-get install -y --no-install-recommends $(cat /tmp/runtime-packages.txt) \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt \
 && useradd --system --create-home graspd
COPY --from=build /opt/graspd/build/server/graspd /usr/local/bin/graspd
COPY --from=build /opt/graspd/assets /opt/graspd/assets
COPY --from=build /opt/graspd/web/dist /opt/graspd/web/dist
WORKDIR /opt/graspd
USER graspd
ENTRYPOINT ["graspd"]
# The server on all interfaces: graspd refuses a non-loopback address without a token, so run
# the image with `-e GRASPD_TOKEN=...` (control needs it; watchers may connect read-only).
EXPOSE 8080
CMD ["serve", "--host", "0.0.0.0", "--port", "8080", "--web", "/opt/graspd/web/dist"]
