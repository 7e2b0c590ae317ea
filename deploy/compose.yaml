# diameshd on a named volume, and a one-shot client that runs a demo
# session against it (create from a synthetic field, refine, extract,
# check, stats). From the repository root:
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
    command: ["--listen=0.0.0.0:50051", "--data_dir=/data"]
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
    environment:
      DIAMESH: /usr/local/bin/diamesh
      SERVER: diameshd:50051
      OUT: /out
      MESH: demo
    volumes:
      - demo-out:/out
    entrypoint: ["/bin/bash", "-euo", "pipefail", "-c"]
    # $$ is a literal $ for compose. The delete makes a second `up` start
    # afresh (the server's volume keeps the mesh otherwise).
    command:
      - |
        "$$DIAMESH" delete --server "$$SERVER" --name "$$MESH" >/dev/null 2>&1 || true
        "$$DIAMESH" create --server "$$SERVER" --name "$$MESH" --dim 3 --max-level 6 --kind diamonds --field sphere
        "$$DIAMESH" refine --server "$$SERVER" --name "$$MESH" --error 0.01 --quiet
        "$$DIAMESH" extract --server "$$SERVER" --name "$$MESH" --out "$$OUT/$$MESH.simplices"
        "$$DIAMESH" extract --server "$$SERVER" --name "$$MESH" --out "$$OUT/$$MESH.vtu"
        "$$DIAMESH" check --mesh "$$OUT/$$MESH.simplices"
        "$$DIAMESH" stats --server "$$SERVER" --name "$$MESH"
        "$$DIAMESH" list --server "$$SERVER"

volumes:
  diamesh-data:
  # The client's .simplices and .vtu; copy them out with e.g.
  #   docker run --rm -v diamesh_demo-out:/out -v "$PWD":/host --entrypoint cp IMAGE -r /out /host/demo-out
  demo-out:
