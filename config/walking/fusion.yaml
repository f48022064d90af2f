# fusion as the walking stack runs it (config/procman/foothold.pmd): only what differs from
# the service's defaults (config/fusion.yaml).
service:
  publish: on_request          # a fused cloud per SEGMENTATION_REQUEST, not 15 per second
