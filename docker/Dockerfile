# demlabd on Debian 12: built by the same scripts CI runs; runs as a non-root user.
FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /opt/demlab
COPY . /opt/demlab
RUN scripts/setup && scripts/build release \
 && useradd --system --home /var/lib/demlab --create-home demlab \
 && install -d -o demlab -g demlab /var/lib/demlab/data
USER demlab
VOLUME ["/var/lib/demlab/data"]
EXPOSE 8080
# Inside a container the daemon must listen beyond loopback, which demlabd allows only with users
# configured: create one first (docker compose run demlabd demlabd user add alice --data ...).
HEALTHCHECK --interval=30s --timeout=5s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/v1/health || exit 1
ENTRYPOINT ["/opt/demlab/build/server/demlabd"]
CMD ["--data", "/var/lib/demlab/data", "--address", "0.0.0.0", "--port", "8080"]
