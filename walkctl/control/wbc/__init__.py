"""The whole-body QP (paper Sec. II): ``controller.WholeBodyController``; its terms in ``terms/``."""
