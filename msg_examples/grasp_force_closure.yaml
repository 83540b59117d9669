{data: true}
