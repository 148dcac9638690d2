"""The figures of docs/validation.md.

Each one measured from runs of the core, set beside its reference (the paper's figure, an analytic
value or a target) at a stated tolerance.

`figures` holds the data model, `runs` the (cached) runs, `checks` the figures themselves,
`document` the text around them; `python -m validation` (`make
validation`) writes the document and `test/test_validation.py` asserts every figure at the
tolerance the document states. Nothing here imports rclpy.
"""
