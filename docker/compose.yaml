# A Ray cluster with PostgreSQL and optuna-dashboard on one host or a swarm. Closed by default:
# it refuses to start without a Ray token and the PostgreSQL and MinIO passwords (each any long
# random string, e.g. `openssl rand -hex 32`; Ray >= 2.61 wants the same token on every node
# and client), and publishes its ports on 127.0.0.1 only (BIND_ADDRESS=0.0.0.0 publishes them
# on every interface: read docs/cluster.md, "Exposing the cluster", first):
#   export RAY_AUTH_TOKEN=... POSTGRES_PASSWORD=... MINIO_ROOT_PASSWORD=...
#   docker compose -f docker/compose.yaml -p reward-sweeper up -d --scale ray-worker=4
#   docker compose -f docker/compose.yaml -p reward-sweeper exec ray-head \
#       sweeper submit /opt/reward-sweeper/studies/pointing_components.yaml --address ray-head:6379
# Ray dashboard: http://127.0.0.1:8265, optuna-dashboard: http://127.0.0.1:8080 (neither asks
# for a login: reach them from elsewhere through an SSH tunnel, see docs/cluster.md).
# Artifacts: `artifacts: /work/runs` in a spec uses the shared volume `artifacts` (one host, or
# a volume every node of a swarm mounts); `artifacts: s3://sweeps/runs` uses the MinIO object
# store below (no shared filesystem; MinIO console: http://127.0.0.1:9001). Every sweeper
# service gets MinIO's endpoint and credentials as the AWS_* variables that S3 clients read;
# set SWEEPER_ARTIFACTS=s3://sweeps/runs for the dashboard to serve the trials' files from there.
x-sweeper: &sweeper
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: reward-sweeper:latest
  environment:
    SWEEPER_STORAGE: postgresql+psycopg://sweeper:${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD to a long random string, the password of the sweeps database}@postgres:5432/sweeps
    MUJOCO_GL: egl
    RAY_AUTH_TOKEN: ${RAY_AUTH_TOKEN:?set RAY_AUTH_TOKEN to a long random string, the token of this Ray cluster}
    AWS_ENDPOINT_URL: http://minio:9000
    AWS_ACCESS_KEY_ID: ${MINIO_ROOT_USER:-sweeper}
    AWS_SECRET_ACCESS_KEY: ${MINIO_ROOT_PASSWORD:?set MINIO_ROOT_PASSWORD to a long random string (8+ characters), the MinIO secret key}
    AWS_DEFAULT_REGION: us-east-1
  volumes:
    - artifacts:/work/runs
  shm_size: 2gb  # Ray's object store lives in /dev/shm
  depends_on:
    postgres:
      condition: service_healthy
    minio-bucket:
      condition: service_completed_successfully

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: sweeper
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:?set POSTGRES_PASSWORD to a long random string, the password of the sweeps database}
      POSTGRES_DB: sweeps
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U sweeper -d sweeps"]
      interval: 5s
      timeout: 5s
      retries: 10

  minio:  # S3-compatible object store for `artifacts: s3://sweeps/...`
    image: minio/minio:latest
    command: server /data --console-address :9001
    environment:
      MINIO_ROOT_USER: ${MINIO_ROOT_USER:-sweeper}
      MINIO_ROOT_PASSWORD: ${MINIO_ROOT_PASSWORD:?set MINIO_ROOT_PASSWORD to a long random string (8+ characters), the MinIO secret key}
    volumes:
      - minio:/data
    ports:
      - "${BIND_ADDRESS:-127.0.0.1}:9001:9001"
    healthcheck:
      test: ["CMD", "mc", "ready", "local"]
      interval: 5s
      timeout: 5s
      retries: 10

  minio-bucket:  # creates the bucket `sweeps` once MinIO is up, then exits
    image: minio/mc:latest
    depends_on:
      minio:
        condition: service_healthy
    environment:
      MINIO_ROOT_USER: ${MINIO_ROOT_USER:-sweeper}
      MINIO_ROOT_PASSWORD: ${MINIO_ROOT_PASSWORD:?set MINIO_ROOT_PASSWORD to a long random string (8+ characters), the MinIO secret key}
    entrypoint: >
      sh -c 'mc alias set local http://minio:9000 "$$MINIO_ROOT_USER" "$$MINIO_ROOT_PASSWORD"
      && mc mb --ignore-existing local/sweeps'

  ray-head:
    <<: *sweeper
    command: >
      ray start --head --block --port=6379 --dashboard-host=0.0.0.0 --dashboard-port=8265
      --num-cpus=${HEAD_CPUS:-1} --disable-usage-stats
    ports:
      - "${BIND_ADDRESS:-127.0.0.1}:8265:8265"

  ray-worker:
    <<: *sweeper
    command: ray start --block --address=ray-head:6379 --disable-usage-stats
    depends_on:
      ray-head:
        condition: service_started
      minio-bucket:
        condition: service_completed_successfully
    deploy:
      replicas: 2

  dashboard:
    <<: *sweeper
    command: sweeper dashboard --host 0.0.0.0 --port 8080 --artifacts ${SWEEPER_ARTIFACTS:-/work/runs}
    ports:
      - "${BIND_ADDRESS:-127.0.0.1}:8080:8080"

volumes:
  artifacts:
  minio:
  pgdata:
