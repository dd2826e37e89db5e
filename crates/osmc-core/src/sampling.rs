//! Rejection sampling of training configurations, thesis Algorithm 1 (filled by the Python-package issue).
