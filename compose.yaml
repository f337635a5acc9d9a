# PostgreSQL, one API process and scalable workers, from the Dockerfile:
#   docker compose up --build --scale worker=4
# The API serves on localhost:8080; workers claim jobs from the database.
name: tbis

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: tbis
      POSTGRES_PASSWORD: tbis
      POSTGRES_DB: tbis
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U tbis -d tbis"]
      interval: 2s
      timeout: 2s
      retries: 30

  api:
    build: .
    command: ["serve", "--addr", "0.0.0.0:8080", "--workers", "0"]
    environment:
      TBIS_DATABASE_URL: postgres://tbis:tbis@postgres:5432/tbis
      TBIS_RETENTION_DAYS: "30"
    ports:
      - "8080:8080"
    depends_on:
      postgres:
        condition: service_healthy

  worker:
    build: .
    command: ["worker"]
    environment:
      TBIS_DATABASE_URL: postgres://tbis:tbis@postgres:5432/tbis
      # One job per core: give each worker container its cores.
      TBIS_WORKERS: "2"
      TBIS_LEASE_SECONDS: "30"
    # SIGTERM gives running jobs back; allow the solvers a moment to stop.
    stop_grace_period: 10s
    depends_on:
      postgres:
        condition: service_healthy

volumes:
  pgdata:
