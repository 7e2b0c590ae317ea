# diamesh: diameshd (gRPC mesh service, RocksDB under /data) and the diamesh CLI.
# Build from the repository root:
#   podman build --format docker -f deploy/Dockerfile -t diamesh .
#   docker build -f deploy/Dockerfile -t diamesh .
# (--format docker: podman's default OCI format drops HEALTHCHECK.)
# BASE_IMAGE may be any Debian 12 image, e.g. one made with debootstrap
# where no registry can be reached (deploy/test-image.sh does that).
ARG BASE_IMAGE=debian:bookworm-slim

FROM ${BASE_IMAGE} AS build
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ARG DEBIAN_FRONTEND=noninteractive
WORKDIR /src
# The package list lives in one place, scripts/install-deps.sh. openssl is
# not a build dependency; service_test uses it to make a TLS certificate
# (without it that test skips).
COPY scripts/install-deps.sh scripts/
RUN bash scripts/install-deps.sh \
 && apt-get install -y -qq --no-install-recommends openssl \
 && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release -DDIAMESH_BENCHMARKS=OFF \
 && cmake --build /build -j "$(nproc)"
# The whole suite, nothing excluded. The service tests start diameshd on
# loopback ports, which a build container has. volume_reader_test's fuel
# case reads ../shared/data, outside the build context, and skips itself.
RUN ctest --test-dir /build --output-on-failure -j "$(nproc)"
RUN mkdir /out \
 && install -m 0755 /build/bin/diameshd /build/bin/diamesh /out/ \
 && bash deploy/runtime-packages.sh /out/diameshd /out/diamesh > /out/runtime-packages \
 && cat /out/runtime-packages

FROM ${BASE_IMAGE} AS runtime
SHELL ["/bin/bash", "-o", "pipefail", "-c"]
ARG DEBIAN_FRONTEND=noninteractive
# Shared libraries: install the Debian packages that own the binaries' ldd
# closure (deploy/runtime-packages.sh) rather than copy .so files: dpkg
# keeps owning them, so apt upgrades and image scanners see them.
COPY --from=build /out/runtime-packages /tmp/runtime-packages
RUN apt-get update -qq \
 && xargs -a /tmp/runtime-packages apt-get install -y -qq --no-install-recommends \
 && rm -rf /var/lib/apt/lists/* /var/cache/apt/*.bin /tmp/runtime-packages
COPY --from=build /out/diameshd /out/diamesh /usr/local/bin/
# Fail the build, not the first start, if a library is missing.
RUN ! ldd /usr/local/bin/diameshd /usr/local/bin/diamesh | grep 'not found' \
 && diameshd --help > /dev/null && diamesh --help > /dev/null
# A fixed uid/gid, so that Kubernetes' runAsUser/fsGroup can name it.
RUN groupadd --system --gid 10001 diamesh \
 && useradd --system --uid 10001 --gid 10001 --home-dir /data --no-create-home \
      --shell /usr/sbin/nologin diamesh \
 && mkdir -p /data && chown 10001:10001 /data && chmod 0750 /data
USER 10001:10001
WORKDIR /data
VOLUME /data
EXPOSE 50051
# Plaintext health check on loopback: change it if you move the port or
# turn TLS on. grpc.health.v1 needs no token, even with --auth-token-file.
HEALTHCHECK --interval=10s --timeout=5s --start-period=10s --retries=3 \
  CMD ["/usr/local/bin/diamesh", "health", "--server", "127.0.0.1:50051", "--timeout", "3"]
# diameshd handles SIGTERM itself (drains calls for 2 s, closes the DB).
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/diameshd"]
# Flags after the image name replace these; keep --listen and --data-dir.
CMD ["--listen=0.0.0.0:50051", "--data-dir=/data"]
