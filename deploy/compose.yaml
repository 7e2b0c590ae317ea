# diameshd on a named volume, and a one-shot client that runs the demo
# session (scripts/demo-session.sh: create from synthetic fields, refine,
# extract, check, stats) against it. From the repository root:
#   docker compose -p diamesh -f deploy/compose.yaml up --build --exit-code-from demo
#   docker compose -p diamesh -f deploy/compose.yaml down   # keeps the volumes; -v removes them
# Where no registry can be reached, build on a local base:
#   BASE_IMAGE=localhost/bookworm-min docker compose -p diamesh -f deploy/compose.yaml up --build
# (No top-level name: docker-compose 1.x, Debian 12's, rejects it; -p names
# the project, and so the volumes diamesh_diamesh-data and diamesh_demo-out.)

# One image for both services; the client's build is a cache hit.
x-image: &image
  image: ${DIAMESH_IMAGE:-localhost/diamesh:latest}
  build:
    context: ..
    dockerfile: deploy/Dockerfile
    args:
      BASE_IMAGE: ${BASE_IMAGE:-debian:bookworm-slim}

services:
  diameshd:
    <<: *image
    command: ["--listen=0.0.0.0:50051", "--data-dir=/data"]
    volumes:
      - diamesh-data:/data
    # Loopback only: no token is set here (see deploy/k8s for one).
    ports:
      - "127.0.0.1:${DIAMESH_PORT:-50051}:50051"
    # The image's HEALTHCHECK, repeated because podman builds in OCI format
    # by default, which drops it; depends_on below waits for it.
    healthcheck:
      test: ["CMD", "/usr/local/bin/diamesh", "health", "--server", "127.0.0.1:50051", "--timeout", "3"]
      interval: 5s
      timeout: 5s
      retries: 12
      start_period: 10s
    # diameshd drains calls for 2 s on SIGTERM, then closes RocksDB.
    stop_grace_period: 15s
    restart: unless-stopped

  demo:
    <<: *image
    depends_on:
      diameshd:
        condition: service_healthy
    restart: "no"
    # scripts/demo-session.sh, mounted rather than baked in, so that the
    # image holds only the two binaries.
    entrypoint: ["/bin/bash", "/usr/local/share/diamesh/demo-session.sh"]
    command: []
    environment:
      DIAMESH: /usr/local/bin/diamesh
      SERVER: diameshd:50051
      OUT: /data
    # The client's own volume on the image's /data, which the diamesh user
    # owns (a fresh volume takes that ownership; a new mount point would be
    # root's).
    volumes:
      - ../scripts/demo-session.sh:/usr/local/share/diamesh/demo-session.sh:ro
      - demo-out:/data

volumes:
  diamesh-data:
  # The client's .simplices and .vtu, e.g. into ./demo-out:
  #   docker run --rm -v diamesh_demo-out:/data -v "$PWD":/host -u 0 --entrypoint cp \
  #     localhost/diamesh:latest -r /data /host/demo-out
  demo-out:
