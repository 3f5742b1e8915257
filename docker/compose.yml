# Runup for a team: API, scalable workers, PostgreSQL, one shared results volume.
#
#   docker compose -f docker/compose.yml up -d --build --scale worker=4
#
# Workers on other hosts: run the same image with `runup worker`, the same RUNUP_DATABASE_URL
# and the results volume mounted at /data (e.g. NFS). See docs/deployment.md.

x-runup-env: &runup-env
  RUNUP_DATABASE_URL: postgresql+psycopg://runup:${POSTGRES_PASSWORD:-runup}@postgres:5432/runup
  RUNUP_DATA_DIR: /data
  RUNUP_API_KEYS: ${RUNUP_API_KEYS:-}
  RUNUP_LEASE_SECONDS: ${RUNUP_LEASE_SECONDS:-30}
  RUNUP_MAX_ATTEMPTS: ${RUNUP_MAX_ATTEMPTS:-3}
  RUNUP_MAX_PARTICLES: ${RUNUP_MAX_PARTICLES:-2000000}
  RUNUP_MAX_DURATION: ${RUNUP_MAX_DURATION:-3600}
  RUNUP_WALL_TIME_LIMIT: ${RUNUP_WALL_TIME_LIMIT:-21600}
  RUNUP_UPLOAD_MAX_BYTES: ${RUNUP_UPLOAD_MAX_BYTES:-209715200}

services:
  postgres:
    image: postgres:16-bookworm
    environment:
      POSTGRES_USER: runup
      POSTGRES_PASSWORD: ${POSTGRES_PASSWORD:-runup}
      POSTGRES_DB: runup
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U runup -d runup"]
      interval: 5s
      timeout: 5s
      retries: 10
    restart: unless-stopped

  api:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: runup:latest
    command: ["runup", "serve", "--workers", "0", "--host", "0.0.0.0", "--port", "8000"]
    environment:
      <<: *runup-env
    volumes:
      - results:/data
    ports:
      - "${RUNUP_PORT:-8000}:8000"
    depends_on:
      postgres:
        condition: service_healthy
    healthcheck:
      test: ["CMD", "python", "-c",
             "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=3)"]
      interval: 10s
      timeout: 5s
      retries: 5
      start_period: 20s
    restart: unless-stopped

  worker:
    image: runup:latest
    command: ["runup", "worker", "--concurrency", "${RUNUP_WORKER_CONCURRENCY:-1}"]
    environment:
      <<: *runup-env
      RUNUP_WORKER_HEARTBEAT_FILE: /tmp/runup-worker-alive
    volumes:
      - results:/data
    depends_on:
      postgres:
        condition: service_healthy
      api:
        condition: service_started
    # On SIGTERM a worker stops its solvers and puts their jobs back in the queue (they resume
    # from their checkpoints on another worker); the grace period covers that for big runs.
    stop_signal: SIGTERM
    stop_grace_period: 2m
    healthcheck:
      test: ["CMD", "python", "-c",
             "import os, sys, time; sys.exit(time.time() - os.path.getmtime('/tmp/runup-worker-alive') > 30)"]
      interval: 15s
      timeout: 5s
      retries: 3
      start_period: 30s
    restart: unless-stopped

volumes:
  results:
  pgdata:
