# A Ray cluster with PostgreSQL and optuna-dashboard on one host or a swarm (Ray >= 2.61 wants
# the same token on every node and client: any long random string, e.g. `openssl rand -hex 32`):
#   export RAY_AUTH_TOKEN=...
#   docker compose -f docker/compose.yaml -p reward-sweeper up -d --scale ray-worker=4
#   docker compose -f docker/compose.yaml -p reward-sweeper exec ray-head \
#       sweeper submit /opt/reward-sweeper/studies/pointing_components.yaml --address ray-head:6379
# Ray dashboard: http://localhost:8265, optuna-dashboard: http://localhost:8080.
x-sweeper: &sweeper
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: reward-sweeper:latest
  environment:
    SWEEPER_STORAGE: postgresql+psycopg://sweeper:${POSTGRES_PASSWORD:-sweeper}@postgres:5432/sweeps
    MUJOCO_GL: egl
    RAY_AUTH_TOKEN: ${RAY_AUTH_TOKEN:?set RAY_AUTH_TOKEN to a long random string, the token of this Ray cluster}
  volumes:
    - artifacts:/work/runs
  shm_size: 2gb  # Ray's object store lives in /dev/shm
  depends_on:
    postgres:
      condition: service_healthy

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: sweeper
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-sweeper}
      POSTGRES_DB: sweeps
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U sweeper -d sweeps"]
      interval: 5s
      timeout: 5s
      retries: 10

  ray-head:
    <<: *sweeper
    command: >
      ray start --head --block --port=6379 --dashboard-host=0.0.0.0 --dashboard-port=8265
      --num-cpus=${HEAD_CPUS:-1} --disable-usage-stats
    ports:
      - "8265:8265"

  ray-worker:
    <<: *sweeper
    command: ray start --block --address=ray-head:6379 --disable-usage-stats
    depends_on:
      - ray-head
    deploy:
      replicas: 2

  dashboard:
    <<: *sweeper
    command: sweeper dashboard --host 0.0.0.0 --port 8080 --artifacts /work/runs
    ports:
      - "8080:8080"

volumes:
  artifacts:
  pgdata:
