FROM python:3.11-slim
ARG PIP_EXTRA_INDEX_URL=""
ENV PIP_EXTRA_INDEX_URL=${PIP_EXTRA_INDEX_URL} PIP_NO_CACHE_DIR=1 MUJOCO_GL=egl
RUN apt-get update && apt-get install -y --no-install-recommends libegl1 libgl1 && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/robonaldo
COPY pyproject.toml README.md ./
COPY robonaldo ./robonaldo
COPY conf ./conf
RUN pip install .
WORKDIR /work
CMD ["robonaldo", "--help"]
