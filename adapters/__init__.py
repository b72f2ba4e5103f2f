"""Where third-party libraries and file formats are spoken.

Installed as :mod:`geoml_math.adapters`. The public modules call these; these
never import the public modules (they may share the private array helpers in
``geoml_math._validation`` and ``geoml_math._numeric``). Every heavy import
happens inside the function that needs it.
"""
