tree: plain_hex
root:
  running: {ticks: 0x_}
