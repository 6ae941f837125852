# Simulator tests (GoogleTest) arrive with issue [3/11].
