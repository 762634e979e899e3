<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../templates/cables.dtd">
<cables default_cable_set="all">
  <cable_set id="all">
    <cable_ideal name="gantry 1" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.2 1.0 2.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 0.15 0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="gantry 2" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.2 1.0 2.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 0.15 0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="gantry 3" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.2 -1.0 2.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 -0.15 0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="gantry 4" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.2 -1.0 2.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 -0.15 0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="gantry 5" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.2 1.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 0.15 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="gantry 6" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.2 1.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 0.15 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="gantry 7" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-1.2 -1.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.15 -0.15 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="gantry 8" attachment_reference="joint">
      <properties>
        <force_min>5</force_min>
        <force_max>800</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>1.2 -1.0 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.15 -0.15 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="r_axis a" attachment_reference="com">
      <properties>
        <force_min>1</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>1</link>
          <location>0.2 0.0 0.0</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.1 0.1 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="r_axis b" attachment_reference="com">
      <properties>
        <force_min>1</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>1</link>
          <location>-0.2 0.0 0.0</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.1 0.0 -0.1</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="p_axis" attachment_reference="joint">
      <properties>
        <force_min>1</force_min>
        <force_max>200</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.5 0.5 0.2</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.1 0.05 -0.3</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>0.05 0.05 -0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="wrist a" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>2</link>
          <location>0.1 0.1 -0.15</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>0.05 0.0 -0.1</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>0.0 0.06 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="wrist b" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>3</link>
          <location>-0.05 -0.05 -0.1</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>0.0 -0.06 -0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="wrist c" attachment_reference="com">
      <properties>
        <force_min>0</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.8 0.2 0.1</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>0.02 0.0 0.0</location>
        </attachment>
        <attachment>
          <link>5</link>
          <location>0.05 0.08 0.0</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="wrist d" attachment_reference="com">
      <properties>
        <force_min>0</force_min>
        <force_max>100</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>4</link>
          <location>0.03 -0.05 0.01</location>
        </attachment>
        <attachment>
          <link>5</link>
          <location>0.0 -0.06 0.02</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
