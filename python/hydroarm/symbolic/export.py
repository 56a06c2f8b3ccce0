"""Exporters (filled below)."""
def to_latex(dyn): raise NotImplementedError
to_c = to_octave = to_python = to_latex
