# ivdc-bench as a container: the CLI is the entry point.
#   docker build -t ivdc-bench .
#   docker run --rm -v "$PWD/reports:/bench/reports" ivdc-bench run configs/fmvss126.yaml
#   docker run --rm ivdc-bench evaluate examples/track_log/*.csv --mapping examples/track_log/mapping.yaml
# The simulation loop is compiled at build time (numba's cache in the image, IVDC_CACHE_DIR), so a
# container's first run does not compile. numba compiles for the build machine's CPU; an image
# meant for other CPUs is built with --build-arg NUMBA_CPU_NAME=generic (portable, a little slower).
FROM python:3.11-slim
ARG NUMBA_CPU_NAME=""
ENV IVDC_CACHE_DIR=/opt/ivdc-bench-cache \
    NUMBA_CPU_NAME=${NUMBA_CPU_NAME} \
    PYTHONDONTWRITEBYTECODE=1
WORKDIR /bench
COPY pyproject.toml README.md LICENSE ./
COPY ivdc_bench ./ivdc_bench
COPY configs ./configs
COPY examples ./examples
RUN pip install --no-cache-dir . && mkdir -p reports \
    # compile every kernel of the loop once (a reduced run, controller on and off; exit 0 with
    # --no-gate), and the report's templates with its report
    && ivdc-bench run configs/quick.yaml -o /tmp/warm-up -q --no-gate -j 1 \
    && rm -rf /tmp/warm-up \
    && chmod -R a+rX "$IVDC_CACHE_DIR"
ENTRYPOINT ["ivdc-bench"]
CMD ["--help"]
