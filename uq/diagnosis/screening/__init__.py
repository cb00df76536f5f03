"""Which candidate effects the data can see, and how a step refits and judges them."""
