{data: 0.01}
