# (filled by the DDS work)
