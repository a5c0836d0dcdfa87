# Install rules for what an operator installs (filled by the deployment work).
