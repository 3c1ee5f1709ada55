"""The service kit: app factory, settings base, errors, health, metrics, logging and the HTTP client."""
