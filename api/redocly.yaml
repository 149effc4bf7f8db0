# The linter's settings for api/openapi.yaml (tests/api/contract/lint.mjs runs it in ctest).
# The recommended rules, every one as shipped; the two warnings they give on purpose are listed,
# with why, in .redocly.lint-ignore.yaml beside this file.
extends:
  - recommended
telemetry: off
