# syntax=docker/dockerfile:1
# The armbench judge as a container image: armbench and armbench-leaderboard on a slim Debian.
#
#   docker build -f deploy/container/Dockerfile -t armbench:latest .     (from the repository root)
#
# The image runs as an unprivileged user; ENTRIES and OUT come from a mounted volume (see
# deploy/kubernetes/). The judge needs no network and no write access outside OUT.

FROM rust:1.95-bookworm AS build
WORKDIR /src
COPY . .
RUN --mount=type=cache,target=/usr/local/cargo/registry \
    --mount=type=cache,target=/src/target \
    cargo build --release --locked -p armbench -p armbench-leaderboard \
    && install -D -m 0755 target/release/armbench /out/armbench \
    && install -D -m 0755 target/release/armbench-leaderboard /out/armbench-leaderboard

FROM debian:bookworm-slim
RUN useradd --system --uid 10001 --home-dir /nonexistent --shell /usr/sbin/nologin armbench
COPY --from=build /out/armbench /out/armbench-leaderboard /usr/local/bin/
USER 10001
WORKDIR /data
ENTRYPOINT []
CMD ["armbench", "--help"]
