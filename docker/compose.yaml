# docker compose -f docker/compose.yaml up --build
services:
  ddrive:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    ports:
      - "127.0.0.1:8080:8080"
      - "127.0.0.1:9000:9000"
    environment:
      DDRIVE_TOKEN: ${DDRIVE_TOKEN:-}
    volumes:
      - ddrive-data:/var/lib/ddrive
volumes:
  ddrive-data:
