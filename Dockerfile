# RoboNaldo on the CPU default: train, evaluate, report and render in a container.
#   docker build -t robonaldo .
#   docker run --rm -v "$PWD/outputs:/work/outputs" robonaldo            # the bounded Stage-1 CPU run (minutes)
#   docker run --rm -v "$PWD/outputs:/work/outputs" robonaldo robonaldo eval checkpoint=... eval.episodes=256
# torch: PIP_EXTRA_INDEX_URL=https://download.pytorch.org/whl/cpu (the default here) takes the CPU wheel; pass
# --build-arg PIP_EXTRA_INDEX_URL=https://download.pytorch.org/whl/cu128 for CUDA. WITH_TEX=1 adds pdflatex for
# report.pdf.
FROM python:3.11-slim
ARG PIP_EXTRA_INDEX_URL="https://download.pytorch.org/whl/cpu"
ARG WITH_TEX=0
ENV PIP_EXTRA_INDEX_URL=${PIP_EXTRA_INDEX_URL} PIP_NO_CACHE_DIR=1 MUJOCO_GL=egl WANDB_MODE=offline
# git: rsl-rl imports it at load; libegl1 + libegl-mesa0 + libgl1: MuJoCo's offscreen EGL rendering through Mesa
RUN apt-get update && apt-get install -y --no-install-recommends git libegl1 libegl-mesa0 libgl1 libgles2 \
    && if [ "$WITH_TEX" = 1 ]; then apt-get install -y --no-install-recommends texlive-latex-base \
       texlive-latex-recommended; fi \
    && rm -rf /var/lib/apt/lists/*
RUN useradd --create-home --uid 1000 robonaldo
WORKDIR /opt/robonaldo
COPY pyproject.toml README.md ./
COPY robonaldo ./robonaldo
COPY conf ./conf
COPY tests ./tests
COPY benchmarks ./benchmarks
RUN pip install '.[test,video,launchers,deploy]'
RUN mkdir -p /work/outputs && chown -R robonaldo /work /opt/robonaldo
USER robonaldo
WORKDIR /work
VOLUME ["/work/outputs"]
# Something useful by default: the README's bounded Stage-1 run; the tests: docker run robonaldo
#   bash -c "cd /opt/robonaldo && python -m pytest -q -n auto"
CMD ["robonaldo", "train", "stage=1", "train=quick"]
