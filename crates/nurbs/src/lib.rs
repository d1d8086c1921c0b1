//! NURBS curves: interpolation, least-squares approximation, evaluation, time
//! parametrisation and smoothness metrics (filled in by the NURBS issue).
