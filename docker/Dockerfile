# Multi-stage image of ddrive-server, installed by the same script as the README.
#   docker build -f docker/Dockerfile -t ddrive .
#   docker run --rm -p 8080:8080 ddrive
FROM debian:12 AS build
WORKDIR /src
COPY .ci/install-deps .ci/install-deps
COPY web/package.json web/package-lock.json web/
RUN apt-get update -qq && apt-get install -y -qq --no-install-recommends sudo nodejs npm \
 && bash .ci/install-deps
COPY . .
RUN cmake --preset release -DDDRIVE_BUILD_TESTS=OFF -DDDRIVE_BUILD_BENCH=OFF \
 && cmake --build --preset release --target ddrive-server ddrive-robot ddrive-sim \
 && cmake --install build/release --prefix /opt/ddrive

FROM debian:12 AS runtime
COPY --from=build /src/.ci/install-deps /opt/ddrive/install-deps
RUN apt-get update -qq && bash /opt/ddrive/install-deps --runtime-only \
 && apt-get install -y -qq --no-install-recommends libspdlog1.10 libfmt9 libmimalloc2.0 libnlopt0 && rm -rf /var/lib/apt/lists/*
COPY --from=build /opt/ddrive /opt/ddrive
EXPOSE 8080 9000
VOLUME /var/lib/ddrive
# Inside a container the dashboard must listen beyond loopback; the token still guards it.
ENTRYPOINT ["/opt/ddrive/bin/ddrive-server", "--bind", "0.0.0.0", "--host", "localhost", \
            "--robot-bind", "0.0.0.0", "--web", "/opt/ddrive/share/ddrive/web", \
            "--data-dir", "/var/lib/ddrive"]
