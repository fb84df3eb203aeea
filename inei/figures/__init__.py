"""Figures of the lecture that are plots rather than renders (matplotlib, no display).

Each figure has a function that returns its data and one that draws it to a PNG or SVG file.
"""
