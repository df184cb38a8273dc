"""Rendering: visibility (G-buffer), shading, display; backends numpy | opencl | vtk."""
