# The service image used by docker-compose.yml (api, worker and migrate share it).
FROM python:3.11-slim
WORKDIR /srv/scissorlift
COPY pyproject.toml setup.py README.md ./
COPY sim sim
COPY app app
COPY workers workers
COPY cli cli
COPY migrations migrations
COPY frontend frontend
# gcc builds the step loop's C force kernel (sim/_kernel.c); without it the extension is
# skipped and the model runs its Python force methods, at half the speed
RUN apt-get update && apt-get install -y --no-install-recommends gcc libc6-dev \
    && pip install --no-cache-dir -e . \
    && python -c "from sim.model import kernel_available; assert kernel_available()" \
    && apt-get purge -y gcc libc6-dev && apt-get autoremove -y && rm -rf /var/lib/apt/lists/*
USER nobody
EXPOSE 8000
CMD ["scissorlift", "serve", "--host", "0.0.0.0"]
