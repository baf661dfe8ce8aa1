"""The bridge between the plain-Python models and pythonfmu: variable tables,
the shared slave base class, model-description post-processing and the build."""
