"""Language understanding shared by the planners and memory: sentence
embeddings, entity linking against the deployment's names, quantities."""
