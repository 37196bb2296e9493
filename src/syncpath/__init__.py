"""syncpath"""
