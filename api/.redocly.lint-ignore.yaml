# Findings of the recommended rules that are right for this API, each with why.
openapi.yaml:
  # A WebSocket route succeeds with 101 Switching Protocols, never with a 2xx; its 101 response
  # carries the schema of the messages the server then sends.
  operation-2xx-response:
    - '#/paths/~1api~1v1~1sessions~1{id}~1stream/get/responses'
    - '#/paths/~1api~1v1~1stream/get/responses'
