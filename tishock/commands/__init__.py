"""The commands: the ``tishock`` command line and the studies and tools it runs.

Everything here uses the library (tishock, tishock.kernels, tishock.scenarios) and nothing in the
library imports from here. One module per command: ``cli`` (``tishock run ...`` and the
dispatcher), ``report``, ``render``, ``sweep``, ``fit``, ``tradeoffs``, ``bench``, ``gpu_check``,
``ablator`` (the built-in ablator profile table: generate, features, plot) and ``eos`` (the diamond
EoS fit that writes its parameter set, and its plots).
"""
