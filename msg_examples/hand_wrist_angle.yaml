{data: 1.05}
