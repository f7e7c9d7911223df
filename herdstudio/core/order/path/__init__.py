"""The motion-path search (report §2.2, Eq. 2-5): the nodes (the matrix checked, outliers,
extremes), the cost, the local moves, the searches and the sparse graph;
``motion.order_cycle`` is the entry point."""
