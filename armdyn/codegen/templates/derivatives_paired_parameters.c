    double p2[2 * ${prepared}];
    for (int i = 0; i < ${prepared}; ++i) p2[i] = p2[${prepared} + i] = p[i];
