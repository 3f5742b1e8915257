# Runup: one image for the API and the workers.
#   docker build -f docker/Dockerfile -t runup .        (from the repository root)
FROM python:3.11-slim-bookworm

# Off-screen VTK (pyvista images) needs Mesa's OSMesa/EGL and a few X libraries, even headless;
# libgomp is Numba's threading layer.
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
        libosmesa6 libegl1 libgl1 libxrender1 libxext6 libsm6 libgomp1 \
 && rm -rf /var/lib/apt/lists/*

ENV PYTHONUNBUFFERED=1 \
    PYTHONDONTWRITEBYTECODE=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    # A fixed Numba cache, filled at build time, so the first job does not pay for compilation
    NUMBA_CACHE_DIR=/opt/runup/numba-cache \
    PYVISTA_OFF_SCREEN=true \
    RUNUP_DATA_DIR=/data

WORKDIR /opt/runup
COPY pyproject.toml README.md* ./
COPY engine ./engine
COPY worker ./worker
COPY service ./service
RUN pip install . && rm -rf build

# Warm the Numba cache: run a tiny scene once (a few hundred particles, seconds).
COPY docker/warmup-scene.json ./warmup-scene.json
RUN runup run warmup-scene.json --out /tmp/warmup && rm -rf /tmp/warmup

RUN useradd --system --uid 1000 --home-dir /data runup \
 && mkdir -p /data \
 && chown -R runup /data "$NUMBA_CACHE_DIR"
USER runup
VOLUME ["/data"]
EXPOSE 8000

# Default: the API alone; compose runs workers from the same image with `runup worker`.
CMD ["runup", "serve", "--workers", "0", "--host", "0.0.0.0", "--port", "8000"]
