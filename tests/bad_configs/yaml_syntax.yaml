# expect: line 4, column 5
name: broken
trials: [20
dims: [2]
