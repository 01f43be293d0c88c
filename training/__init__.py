"""CMHANet training package: model, losses, data, training loop and export."""
