"""DFGAP reference model in PyTorch (Debian's torch 1.13 through /usr/bin/python3).

The float model here is the reference the C++ engine (model/) is checked against; its modules
follow the paper's equations, cited by number in each file.
"""
