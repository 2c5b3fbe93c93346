map:
  enabled: true
  scale: 2
