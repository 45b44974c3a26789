# reward-sweeper, CPU image: docker build -f docker/Dockerfile -t reward-sweeper .
# GPU variant: --build-arg PIP_TORCH_ARGS="" (PyPI's default CUDA build of torch) and run with
# --gpus all; the trainer picks the device from the sweep's `train.device`.
FROM python:3.11-slim-bookworm

ARG PIP_TORCH_ARGS="--index-url https://download.pytorch.org/whl/cpu"
ARG TORCH_SPEC="torch==2.13.0"
ENV DEBIAN_FRONTEND=noninteractive \
    PIP_TORCH_ARGS=${PIP_TORCH_ARGS} \
    TORCH_SPEC=${TORCH_SPEC} \
    SYSTEM_PACKAGES="libegl1 libegl-mesa0 libgl1-mesa-dri" \
    VENV=/opt/venv \
    MUJOCO_GL=egl

RUN apt-get update && apt-get install -y --no-install-recommends make \
    && rm -rf /var/lib/apt/lists/*
WORKDIR /opt/reward-sweeper
COPY . .
RUN apt-get update && docker/install.sh && rm -rf /var/lib/apt/lists/* /root/.cache/pip
ENV PATH=/opt/venv/bin:$PATH
# artifacts (runs/) live on a volume that every node of the cluster mounts at /work/runs
WORKDIR /work
CMD ["sweeper", "--help"]
