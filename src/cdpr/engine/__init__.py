"""The two engines that run a System: the compiled loop and the readable Python loop."""
