tree: inf_q
root:
  q_success: {held: peg, lambda_success: .inf}
