# ui/: MainWindow and its panels
