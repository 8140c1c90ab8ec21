"""rbcad geometry handed to the libraries and formats that consume exact NURBS (issue 14).

One module per library, each written on that library's own objects and writers, and read back by its own
reader in the tests: :mod:`rbcad.interop.splipy` (SINTEF's splipy: ``Curve``/``Surface``, GoTools ``.g2``).
Pure maths and the library: nothing here imports OpenCascade.
"""
