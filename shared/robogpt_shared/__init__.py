"""RoboGPT shared package: wire contracts, the service kit, clients, the episode store and ontology data."""

__version__ = "0.1.0"
