"""rbcad geometry handed to the libraries and formats that consume exact NURBS (issue 14).

One module per library, each written on that library's own objects and writers, and read back by its own
reader in the tests: :mod:`rbcad.interop.splipy` (SINTEF's splipy: ``Curve``/``Surface``, GoTools ``.g2``),
:mod:`rbcad.interop.gismo` (G+Smo XML, multi-patches with interfaces, read by pygismo), :mod:`rbcad.interop.rhino`
(rhino3dm, ``.3dm``), :mod:`rbcad.interop.dxf` (exact ``SPLINE``s through ezdxf) and :mod:`rbcad.interop.nutils`
(the exact map and NURBS basis of a patch for nutils' finite elements).
Pure maths and the library: nothing here imports OpenCascade.
"""
