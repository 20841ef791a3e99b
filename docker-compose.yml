# Postgres, a one-shot migration, the API and scalable workers:
#   SCISSORLIFT_API_TOKEN=... docker compose up --scale worker=4
x-scissorlift: &scissorlift
  build: .
  image: scissorlift:latest
  environment:
    SCISSORLIFT_DATABASE_URL: postgresql+psycopg://scissorlift:scissorlift@postgres:5432/scissorlift
    SCISSORLIFT_API_TOKEN: ${SCISSORLIFT_API_TOKEN:?set SCISSORLIFT_API_TOKEN for the API}

services:
  postgres:
    image: postgres:15
    environment:
      POSTGRES_USER: scissorlift
      POSTGRES_PASSWORD: scissorlift
      POSTGRES_DB: scissorlift
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U scissorlift -d scissorlift"]
      interval: 5s
      timeout: 3s
      retries: 10

  migrate:
    <<: *scissorlift
    command: ["scissorlift", "db", "upgrade"]
    restart: "no"
    depends_on:
      postgres:
        condition: service_healthy

  api:
    <<: *scissorlift
    command: ["scissorlift", "serve", "--host", "0.0.0.0", "--port", "8000", "--workers", "0"]
    ports:
      - "8000:8000"
    restart: unless-stopped
    depends_on:
      migrate:
        condition: service_completed_successfully
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/api/health')"]
      interval: 10s
      timeout: 3s
      retries: 5

  worker:
    <<: *scissorlift
    command: ["scissorlift", "worker", "--concurrency", "1"]
    restart: unless-stopped
    stop_signal: SIGTERM
    stop_grace_period: 10m
    depends_on:
      migrate:
        condition: service_completed_successfully

volumes:
  pgdata:
