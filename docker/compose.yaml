# A lab server: one demlabd with its data on a named volume (docs/operations.md, section 9).
# From the repository root:
#   docker compose -f docker/compose.yaml up -d --build
# First start: the one-shot service `init` creates the admin user `admin` (DEMLAB_ADMIN_USER)
# while the catalog has no active user, and writes its token, mode 0600, into the volume:
#   docker compose -f docker/compose.yaml exec demlabd cat /var/lib/demlab/data/initial-admin-token
#   docker compose -f docker/compose.yaml exec demlabd rm /var/lib/demlab/data/initial-admin-token
# On every later `up`, `init` finds the users and does nothing. More users (DEMLAB_DATA is set
# in the image, so no --data):
#   docker compose -f docker/compose.yaml exec demlabd demlabd user add alice
# The project name stays the directory's (docker), so the volume is docker_demlab-data, as it
# was with the earlier single-service file.

# One image for both services (built once; the second build is all cache hits).
x-demlab-image: &demlab-image
  image: demlab:${DEMLAB_TAG:-local}
  build:
    context: ..
    dockerfile: docker/Dockerfile

services:
  init:
    <<: *demlab-image
    command: ["init"]
    environment:
      DEMLAB_ADMIN_USER: ${DEMLAB_ADMIN_USER:-admin}
    volumes:
      - demlab-data:/var/lib/demlab/data
    restart: "no"
    healthcheck:
      disable: true

  demlabd:
    <<: *demlab-image
    depends_on:
      init:
        condition: service_completed_successfully
    ports:
      - "8080:8080"
    volumes:
      - demlab-data:/var/lib/demlab/data
    # Up again after a crash and after a reboot of the host. Exit 2 (bad option or setting) and
    # exit 3 (no user, lock held, address in use) do not loop: the entrypoint then reports the
    # cause, stays up as unhealthy and waits to be fixed (docker compose logs demlabd).
    restart: unless-stopped
    # SIGTERM drains: running jobs checkpoint at their next step before demlabd exits 0.
    stop_grace_period: 120s
    # Settings: any option of `demlabd --help` as its DEMLAB_* variable, e.g.
    # environment:
    #   DEMLAB_WORKERS: "8"
    #   DEMLAB_MAX_WALL_TIME_S: "86400"

volumes:
  demlab-data:
