# The service image used by docker-compose.yml (api, worker and migrate share it).
FROM python:3.11-slim
WORKDIR /srv/scissorlift
COPY pyproject.toml README.md ./
COPY sim sim
COPY app app
COPY workers workers
COPY cli cli
COPY migrations migrations
COPY frontend frontend
RUN pip install --no-cache-dir -e .
USER nobody
EXPOSE 8000
CMD ["scissorlift", "serve", "--host", "0.0.0.0"]
