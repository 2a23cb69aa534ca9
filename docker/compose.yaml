# A lab server: one demlabd with its data on a named volume.
services:
  demlabd:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "8080:8080"
    volumes:
      - demlab-data:/var/lib/demlab/data
    restart: unless-stopped
    stop_grace_period: 60s   # SIGTERM drains: running jobs checkpoint before exit
volumes:
  demlab-data:
