# syntax=docker/dockerfile:1
# tbis serve: multi-stage build (Rust builder -> Debian slim runtime),
# non-root user, the SQLite database on a volume.

FROM rust:1.95-slim-bookworm AS builder
WORKDIR /src
COPY Cargo.toml Cargo.lock ./
COPY src ./src
COPY assets ./assets
COPY migrations ./migrations
COPY benches ./benches
COPY tests ./tests
COPY openapi.yaml ./
RUN cargo build --release --locked --bin tbis

FROM debian:bookworm-slim AS runtime
RUN groupadd --system --gid 10001 tbis \
    && useradd --system --uid 10001 --gid tbis --home-dir /var/lib/tbis --shell /usr/sbin/nologin tbis \
    && mkdir -p /var/lib/tbis \
    && chown tbis:tbis /var/lib/tbis
COPY --from=builder /src/target/release/tbis /usr/local/bin/tbis
USER 10001:10001
WORKDIR /var/lib/tbis
VOLUME ["/var/lib/tbis"]
ENV TBIS_DATABASE_URL=sqlite:///var/lib/tbis/tbis.db \
    RUST_LOG=info
EXPOSE 8080
ENTRYPOINT ["/usr/local/bin/tbis"]
CMD ["serve", "--addr", "0.0.0.0:8080"]
