# Added by scripts/compose-test (`-f compose.yaml -f scripts/compose/pip-ca.yaml`): pip inside the image
# builds trusts PIP_CA_BUNDLE (a TLS-intercepting proxy's CA), given as the build secret `pip_ca`,
# which the Dockerfile mounts only while pip runs: it is never stored in an image.
services:
  planner: { build: { secrets: [pip_ca] } }
  perception: { build: { secrets: [pip_ca] } }
  replan: { build: { secrets: [pip_ca] } }
  simulator: { build: { secrets: [pip_ca] } }
  orchestrator: { build: { secrets: [pip_ca] } }
  worker: { build: { secrets: [pip_ca] } }

secrets:
  pip_ca:
    file: ${PIP_CA_BUNDLE:-/etc/ssl/certs/ca-certificates.crt}
