kalman: {q: -1}
unknown: 1
