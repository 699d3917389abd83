<?xml version="1.0"?>
<scene name="x"/>
