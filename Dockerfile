# ivdc-bench as a container: the CLI is the entry point.
#   docker build -t ivdc-bench .
#   docker run --rm -v "$PWD/reports:/bench/reports" ivdc-bench run configs/fmvss126.yaml
FROM python:3.11-slim
WORKDIR /bench
COPY pyproject.toml README.md LICENSE ./
COPY ivdc_bench ./ivdc_bench
COPY configs ./configs
RUN pip install --no-cache-dir . && mkdir -p reports
ENTRYPOINT ["ivdc-bench"]
CMD ["--help"]
