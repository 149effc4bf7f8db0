# Server tests (see tests/server/).
